// SMPL / SMPL-X skinning: shape blend, pose blend from (R - I) features, kinematic chain, LBS.
// GCC 12 warns falsely inside Eigen's AVX-512 packet code (_mm512_undefined_pd).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "evaluator/physical/body_model.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "io/input_error.hpp"
#include "io/npy_unsigned.hpp"

namespace unihm {
namespace {

constexpr int kPosedJoints = 22;  // root + the 21 body_pose joints; the rest stay at zero pose

using RowsF = BodyModel::RowsF;
using Mat3 = Eigen::Matrix3d;

Mat3 rodrigues(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  Mat3 k;
  k << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  if (angle < 1e-12) return Mat3::Identity() + k;  // first order: exact to rounding at this size
  k /= angle;
  return Mat3::Identity() + std::sin(angle) * k + (1 - std::cos(angle)) * k * k;
}

RowsF rows_of(const NpyArray& a, std::int64_t rows, std::int64_t cols) {
  const std::vector<float> v = a.to_float32();
  return Eigen::Map<const RowsF>(v.data(), rows, cols);
}

const NpyArray& need(const std::map<std::string, NpyArray>& m, const std::string& key, const std::string& path) {
  auto it = m.find(key);
  if (it == m.end())
    throw InputError(path, key, "missing (an SMPL/SMPL-X .npz has v_template, shapedirs, posedirs, "
                                "J_regressor, weights, kintree_table, f)");
  if (!it->second.is_numeric()) throw InputError(path, key, "must be numeric");
  return it->second;
}

void need_shape(const NpyArray& a, const std::vector<std::int64_t>& shape, const std::string& path,
                const std::string& key, const char* expected) {
  if (a.shape != shape)
    throw InputError(path, key, fmt::format("wrong shape: expected {} = ({}), got ({})", expected,
                                            fmt::join(shape, ", "), fmt::join(a.shape, ", ")));
}

std::map<std::string, NpyArray> read_members(const std::string& path) {
  try {
    return load_npz_members(path, {"v_template", "shapedirs", "posedirs", "J_regressor", "weights",
                                   "kintree_table", "f"});
  } catch (const InputError& e) {
    if (e.key() == "J_regressor")
      throw InputError(path, "J_regressor",
                       "cannot be read (a pickled scipy sparse matrix?): save it dense, e.g. "
                       "np.savez(out, J_regressor=np.asarray(J.todense(), np.float32), ...)");
    throw;
  }
}

}  // namespace

BodyModel::BodyModel(RowsF v_template, RowsF shapedirs, RowsF posedirs, RowsF j_regressor, RowsF weights,
                     std::vector<std::int64_t> parents,
                     Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces, const std::string& label)
    : v_template_(std::move(v_template)),
      shapedirs_(std::move(shapedirs)),
      posedirs_(std::move(posedirs)),
      j_regressor_(std::move(j_regressor)),
      weights_(std::move(weights)),
      parents_(std::move(parents)),
      faces_(std::move(faces)) {
  const std::int64_t v = v_template_.rows(), j = static_cast<std::int64_t>(parents_.size());
  auto fail = [&](const char* key, const std::string& why) { throw InputError(label, key, why); };
  if (v == 0 || v_template_.cols() != 3) fail("v_template", "must be (V, 3) with V > 0");
  if (j < kPosedJoints) fail("kintree_table", fmt::format("has {} joints; SMPL needs at least 22", j));
  if (shapedirs_.rows() != 3 * v) fail("shapedirs", fmt::format("must be (V, 3, B) with V = {}", v));
  if (posedirs_.rows() != 3 * v || posedirs_.cols() != 9 * (j - 1))
    fail("posedirs", fmt::format("must be (V, 3, 9 (J - 1)) = ({}, 3, {})", v, 9 * (j - 1)));
  if (j_regressor_.rows() != j || j_regressor_.cols() != v)
    fail("J_regressor", fmt::format("must be (J, V) = ({}, {})", j, v));
  if (weights_.rows() != v || weights_.cols() != j) fail("weights", fmt::format("must be (V, J) = ({}, {})", v, j));
  parents_[0] = -1;  // SMPL files store 2^32 - 1 (or garbage) for the root
  for (std::int64_t k = 1; k < j; ++k)
    if (parents_[k] < 0 || parents_[k] >= k)
      fail("kintree_table", fmt::format("joint {} has parent {}: parents must precede children", k, parents_[k]));
  if (!v_template_.allFinite() || !shapedirs_.allFinite() || !posedirs_.allFinite() || !j_regressor_.allFinite() ||
      !weights_.allFinite())
    fail("v_template", "model arrays hold non-finite values");
}

BodyModel BodyModel::load(const std::string& path) {
  const auto m = read_members(path);
  const NpyArray& vt = need(m, "v_template", path);
  if (vt.shape.size() != 2 || vt.shape[1] != 3) throw InputError(path, "v_template", "must be (V, 3)");
  const std::int64_t v = vt.shape[0];
  const NpyArray& kt = need(m, "kintree_table", path);
  if (kt.shape.size() != 2 || kt.shape[0] != 2) throw InputError(path, "kintree_table", "must be (2, J)");
  const std::int64_t j = kt.shape[1];
  const std::vector<std::int64_t> table = kt.to_int64();
  std::vector<std::int64_t> parents(table.begin(), table.begin() + j);

  const NpyArray& sd = need(m, "shapedirs", path);
  if (sd.shape.size() != 3 || sd.shape[0] != v || sd.shape[1] != 3)
    throw InputError(path, "shapedirs", fmt::format("must be (V, 3, B) with V = {}", v));
  const NpyArray& pd = need(m, "posedirs", path);
  RowsF posedirs;
  if (pd.shape.size() == 3 && pd.shape[0] == v && pd.shape[1] == 3)
    posedirs = rows_of(pd, 3 * v, pd.shape[2]);
  else if (pd.shape.size() == 2 && pd.shape[1] == 3 * v)  // (P, V*3), as smplx stores it transposed
    posedirs = rows_of(pd, pd.shape[0], 3 * v).transpose();
  else
    throw InputError(path, "posedirs", fmt::format("must be (V, 3, P) or (P, V*3) with V = {}", v));
  const NpyArray& jr = need(m, "J_regressor", path);
  need_shape(jr, {j, v}, path, "J_regressor", "(J, V)");
  const NpyArray& w = need(m, "weights", path);
  need_shape(w, {v, j}, path, "weights", "(V, J)");
  const NpyArray& f = need(m, "f", path);
  if (f.shape.size() != 2 || f.shape[1] != 3 || !f.is_integer()) throw InputError(path, "f", "must be integer (F, 3)");
  const std::vector<std::int64_t> fv = f.to_int64();
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces(f.shape[0], 3);
  for (std::int64_t k = 0; k < f.shape[0] * 3; ++k) {
    if (fv[k] < 0 || fv[k] >= v) throw InputError(path, "f", fmt::format("face index {} outside [0, {})", fv[k], v));
    faces.data()[k] = static_cast<std::int32_t>(fv[k]);
  }
  return BodyModel(rows_of(vt, v, 3), rows_of(sd, 3 * v, sd.shape[2]), std::move(posedirs), rows_of(jr, j, v),
                   rows_of(w, v, j), std::move(parents), std::move(faces), path);
}

BodyModel::Posed BodyModel::forward(const Eigen::Ref<const RowsF>& root_trans, const Eigen::Ref<const RowsF>& root_orient,
                                    const Eigen::Ref<const RowsF>& body_pose, const Eigen::VectorXf& betas) const {
  const std::int64_t t = root_trans.rows(), v = num_vertices(), j = num_joints();
  if (root_trans.cols() != 3 || root_orient.cols() != 3 || body_pose.cols() != 63 || root_orient.rows() != t ||
      body_pose.rows() != t)
    throw std::invalid_argument("BodyModel::forward: expected root_trans (T,3), root_orient (T,3), body_pose (T,63)");
  if (betas.size() > num_betas())
    throw std::invalid_argument(fmt::format("BodyModel::forward: {} betas, the model has {}", betas.size(), num_betas()));
  // Shape blend and rest joints are shared by all frames.
  Eigen::VectorXf shaped = Eigen::Map<const Eigen::VectorXf>(v_template_.data(), 3 * v);
  if (betas.size() > 0) shaped += shapedirs_.leftCols(betas.size()) * betas;
  const RowsF rest = Eigen::Map<const RowsF>(shaped.data(), v, 3);
  const Eigen::MatrixXd rest_joints = (j_regressor_ * rest).cast<double>();
  Posed out;
  out.frames = t;
  out.vertices.resize(static_cast<std::size_t>(t * v * 3));
  out.joints.resize(static_cast<std::size_t>(t * j * 3));
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t f = 0; f < t; ++f) {
    std::vector<Mat3> rot(static_cast<std::size_t>(j), Mat3::Identity());
    rot[0] = rodrigues(root_orient.row(f).transpose().cast<double>());
    for (int k = 1; k < kPosedJoints; ++k) rot[k] = rodrigues(body_pose.row(f).segment<3>(3 * (k - 1)).transpose().cast<double>());
    Eigen::VectorXf feature((kPosedJoints - 1) * 9);  // (R - I) of joints 1..21, row-major
    for (int k = 1; k < kPosedJoints; ++k)
      for (int r = 0; r < 9; ++r) feature[(k - 1) * 9 + r] = static_cast<float>(rot[k](r / 3, r % 3) - (r / 3 == r % 3));
    const Eigen::VectorXf posed = shaped + posedirs_.leftCols(feature.size()) * feature;
    // Global transforms G_k = G_parent [R_k | J_k - J_parent]; skinning uses G_k with the rest joint removed.
    std::vector<Eigen::Matrix<double, 3, 4>> skin(static_cast<std::size_t>(j));
    std::vector<Mat3> g_rot(static_cast<std::size_t>(j));
    std::vector<Eigen::Vector3d> g_pos(static_cast<std::size_t>(j));
    for (std::int64_t k = 0; k < j; ++k) {
      const Eigen::Vector3d jk = rest_joints.row(k).transpose();
      if (k == 0) {
        g_rot[0] = rot[0];
        g_pos[0] = jk;
      } else {
        const std::int64_t p = parents_[k];
        g_rot[k] = g_rot[p] * rot[k];
        g_pos[k] = g_rot[p] * (jk - rest_joints.row(p).transpose()) + g_pos[p];
      }
      skin[k].leftCols<3>() = g_rot[k];
      skin[k].col(3) = g_pos[k] - g_rot[k] * jk;
    }
    const Eigen::Vector3d trans = root_trans.row(f).transpose().cast<double>();
    float* jo = out.joints.data() + f * j * 3;
    for (std::int64_t k = 0; k < j; ++k)
      Eigen::Map<Eigen::Vector3f>(jo + 3 * k) = (g_pos[k] + trans).cast<float>();
    float* vo = out.vertices.data() + f * v * 3;
    for (std::int64_t i = 0; i < v; ++i) {
      Eigen::Matrix<double, 3, 4> blend = Eigen::Matrix<double, 3, 4>::Zero();
      for (std::int64_t k = 0; k < j; ++k) {
        const float w = weights_(i, k);
        if (w != 0.0f) blend += static_cast<double>(w) * skin[k];
      }
      const Eigen::Vector3d p = posed.segment<3>(3 * i).cast<double>();
      Eigen::Map<Eigen::Vector3f>(vo + 3 * i) = (blend.leftCols<3>() * p + blend.col(3) + trans).cast<float>();
    }
  }
  return out;
}

}  // namespace unihm
