#pragma once
// SMPL / SMPL-X linear blend skinning from a user-supplied model .npz (SMPLX_NEUTRAL.npz layout).
// The model's own frame is y-up (SMPL and SMPL-X rest poses stand along +y), like unihm-eval's world;
// root_orient turns it as the motion says. body_pose drives joints 1..21; every other joint (SMPL's
// hands, SMPL-X's jaw, eyes and fingers) stays at zero pose, and expression coefficients are zero.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace unihm {

class BodyModel {
 public:
  using RowsF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  // Reads v_template (V,3), shapedirs (V,3,B), posedirs (V,3,P) or (P,V*3), J_regressor (J,V) dense,
  // weights (V,J), kintree_table (2,J), f (F,3). Other members (SMPL-X's pickled dicts) are skipped.
  // Throws InputError naming the file and key (a scipy sparse J_regressor is refused with the fix).
  static BodyModel load(const std::string& path);

  std::int64_t num_vertices() const { return v_template_.rows(); }
  std::int64_t num_joints() const { return static_cast<std::int64_t>(parents_.size()); }
  std::int64_t num_betas() const { return shapedirs_.cols(); }
  const std::vector<std::int64_t>& parents() const { return parents_; }
  const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>& faces() const { return faces_; }

  struct Posed {
    std::int64_t frames = 0;
    std::vector<float> vertices;  // (T, V, 3)
    std::vector<float> joints;    // (T, J, 3)
  };
  // root_trans (T,3), root_orient (T,3) and body_pose (T,63) axis-angle; betas: the first
  // betas.size() <= num_betas() shape coefficients (the rest 0). Frames in parallel, deterministic.
  // Throws std::invalid_argument on mismatched shapes.
  Posed forward(const Eigen::Ref<const RowsF>& root_trans, const Eigen::Ref<const RowsF>& root_orient,
                const Eigen::Ref<const RowsF>& body_pose, const Eigen::VectorXf& betas = {}) const;

  // Direct construction (tests, bindings); validated like load (label names the source in errors).
  BodyModel(RowsF v_template, RowsF shapedirs, RowsF posedirs, RowsF j_regressor, RowsF weights,
            std::vector<std::int64_t> parents, Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces,
            const std::string& label = "body model");

 private:
  RowsF v_template_;   // (V, 3)
  RowsF shapedirs_;    // (V*3, B)
  RowsF posedirs_;     // (V*3, 9*(J-1))
  RowsF j_regressor_;  // (J, V)
  RowsF weights_;      // (V, J)
  std::vector<std::int64_t> parents_;  // parents_[0] = -1
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faces_;
};

}  // namespace unihm
