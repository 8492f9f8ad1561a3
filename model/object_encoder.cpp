// PointNet++ SSG object encoder (see object_encoder.hpp).
#include "model/object_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "model/point_sampling.hpp"

namespace unihm {

namespace {

[[noreturn]] void bad_config(const WeightReader& w, const std::string& key, const std::string& problem) {
  throw WeightFileError(w.file().path(), "", "metadata '" + key + "' " + problem);
}

// "64,64,128" -> {64, 64, 128}.
std::vector<int> meta_int_list(const WeightReader& w, const std::string& key, const std::string& fallback) {
  const std::string text = w.meta_string(key, fallback);
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v <= 0) bad_config(w, key, "= '" + text + "' is not a list of positive integers");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) bad_config(w, key, "is an empty list");
  return out;
}

SetAbstractionConfig read_level(const WeightReader& w, const std::string& level, int npoint, float radius, int nsample,
                                const std::string& mlp) {
  SetAbstractionConfig c;
  const std::string k = "object." + level + ".";
  c.mlp = meta_int_list(w, k + "mlp", mlp);
  if (npoint == 0) return c;  // the global level has no sampling
  c.npoint = w.meta_int(k + "npoint", npoint);
  c.radius = w.meta_float(k + "radius", radius);
  c.nsample = w.meta_int(k + "nsample", nsample);
  if (c.npoint < 1) bad_config(w, k + "npoint", "must be >= 1");
  if (!(c.radius > 0.0f)) bad_config(w, k + "radius", "must be > 0");
  if (c.nsample < 1) bad_config(w, k + "nsample", "must be >= 1");
  return c;
}

// Linear (out, in) [+ bias] followed by eval-mode BatchNorm1d(out), folded into one Linear:
// W' = s W, b' = s (b - mean) + beta with s = gamma / sqrt(var + eps) (folded in double).
nn::Linear folded_layer(const WeightReader& w, int in, int out, float eps) {
  nn::Linear lin = w.linear("linear", in, out, w.has("linear.bias"));
  const WeightReader bn = w.child("bn");
  const Eigen::RowVectorXf gamma = bn.vector("weight", out), beta = bn.vector("bias", out);
  const Eigen::RowVectorXf mean = bn.vector("running_mean", out), var = bn.vector("running_var", out);
  Eigen::RowVectorXf bias(out);
  for (int o = 0; o < out; ++o) {
    const double s = gamma[o] / std::sqrt(static_cast<double>(var[o]) + eps);
    const double b = lin.bias.size() ? lin.bias[o] : 0.0;
    lin.weight.row(o) = (lin.weight.row(o).cast<double>() * s).cast<float>();
    bias[o] = static_cast<float>(s * (b - mean[o]) + beta[o]);
  }
  lin.bias = bias;
  lin.weight_half.clear();  // the folded weight is no longer the file's
  lin.half_format = nn::HalfFormat::none;
  return lin;
}

// dst[c] = max over r < rows of src[r * cols + c] (row-major block). Plain loops: Eigen's AVX-512
// max reduction trips a GCC 12 -Wmaybe-uninitialized false positive.
void column_max(const float* src, Eigen::Index rows, Eigen::Index cols, float* dst) {
  std::copy(src, src + cols, dst);
  for (Eigen::Index r = 1; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) dst[c] = std::max(dst[c], src[r * cols + c]);
}

}  // namespace

void ObjectEncoder::SharedMlp::apply(RowMatrixF& x, RowMatrixF& scratch) const {
  for (const nn::Linear& l : layers) {
    l.forward(x, scratch);
    x.swap(scratch);
    nn::relu(x);
  }
}

ObjectEncoder::ObjectEncoder(const WeightReader& w) {
  ObjectEncoderConfig& c = config_;
  c.num_points = w.meta_int("object.num_points", 1024);
  c.sa1 = read_level(w, "sa1", 512, 0.2f, 32, "64,64,128");
  c.sa2 = read_level(w, "sa2", 128, 0.4f, 64, "128,128,256");
  c.sa3 = read_level(w, "sa3", 0, 0.0f, 0, "512,1024");
  c.dim = w.meta_int("object.dim", 512);
  c.bn_eps = w.meta_float("object.bn_eps", 1e-5f);
  if (c.sa2.npoint > c.sa1.npoint) bad_config(w, "object.sa2.npoint", "exceeds object.sa1.npoint");
  if (c.num_points < c.sa1.npoint) bad_config(w, "object.num_points", "is below object.sa1.npoint");
  // Input widths: SA1 sees relative xyz only; later levels xyz + the previous level's features.
  const auto read_mlp = [&](const std::string& name, int in, const std::vector<int>& widths) {
    SharedMlp mlp;
    const WeightReader m = w.child(name).child("mlp");
    for (std::size_t j = 0; j < widths.size(); ++j) {
      mlp.layers.push_back(folded_layer(m.child(std::to_string(j)), in, widths[j], c.bn_eps));
      in = widths[j];
    }
    return mlp;
  };
  sa1_ = read_mlp("sa1", 3, c.sa1.mlp);
  sa2_ = read_mlp("sa2", 3 + c.sa1.mlp.back(), c.sa2.mlp);
  sa3_ = read_mlp("sa3", 3 + c.sa2.mlp.back(), c.sa3.mlp);
  head_ = w.linear("head", c.sa3.mlp.back(), c.dim);
}

ObjectEncoder ObjectEncoder::load(const std::string& path) {
  const SafetensorsFile file = SafetensorsFile::open(path);
  return ObjectEncoder(WeightReader(file, "object."));
}

RowMatrixF ObjectEncoder::set_abstraction(const SetAbstractionConfig& cfg, const SharedMlp& mlp,
                                          const Eigen::Ref<const RowMatrixF>& xyz, const RowMatrixF* features,
                                          RowMatrixF& new_xyz) const {
  const std::vector<int> centre = farthest_point_sampling(xyz, cfg.npoint);
  new_xyz.resize(cfg.npoint, 3);
  for (int m = 0; m < cfg.npoint; ++m) new_xyz.row(m) = xyz.row(centre[static_cast<std::size_t>(m)]);
  const RowMatrixI group = ball_query(xyz, new_xyz, cfg.radius, cfg.nsample);
  const int ns = cfg.nsample, channels = features ? static_cast<int>(features->cols()) : 0;
  RowMatrixF x(static_cast<Eigen::Index>(cfg.npoint) * ns, 3 + channels), scratch;
#pragma omp parallel for schedule(static)
  for (int m = 0; m < cfg.npoint; ++m)
    for (int s = 0; s < ns; ++s) {
      const int g = group(m, s);
      const Eigen::Index row = static_cast<Eigen::Index>(m) * ns + s;
      x.row(row).head<3>() = xyz.row(g) - new_xyz.row(m);  // centred on the centroid, as PointNet++
      if (channels) x.row(row).tail(channels) = features->row(g);
    }
  mlp.apply(x, scratch);
  RowMatrixF pooled(cfg.npoint, x.cols());
#pragma omp parallel for schedule(static)
  for (int m = 0; m < cfg.npoint; ++m)
    column_max(x.row(static_cast<Eigen::Index>(m) * ns).data(), ns, x.cols(), pooled.row(m).data());
  return pooled;
}

Eigen::RowVectorXf ObjectEncoder::encode(const Eigen::Ref<const RowMatrixF>& points) const {
  if (points.cols() != 3)
    throw std::invalid_argument("ObjectEncoder: points must be (N, 3), got " + std::to_string(points.cols()) +
                                " columns");
  if (points.rows() < config_.sa1.npoint)
    throw std::invalid_argument("ObjectEncoder: " + std::to_string(points.rows()) + " points, need at least " +
                                std::to_string(config_.sa1.npoint));
  if (!points.allFinite()) throw std::invalid_argument("ObjectEncoder: points contain NaN or infinity");
  RowMatrixF xyz1, xyz2;
  const RowMatrixF f1 = set_abstraction(config_.sa1, sa1_, points, nullptr, xyz1);
  const RowMatrixF f2 = set_abstraction(config_.sa2, sa2_, xyz1, &f1, xyz2);
  RowMatrixF x(xyz2.rows(), 3 + f2.cols()), scratch;  // group all: absolute xyz + features
  x << xyz2, f2;
  sa3_.apply(x, scratch);
  Eigen::RowVectorXf global(x.cols());  // max over the npoint2 rows
  column_max(x.data(), x.rows(), x.cols(), global.data());
  return head_(global);
}

}  // namespace unihm
