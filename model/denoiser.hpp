#pragma once
// The UniHM trajectory denoiser (unihm_spec.md "Denoiser"): a lightweight MLP that predicts the clean
// chunk x0 (8 frames x dof, normalised, frame-major) from a noisy x_t, the backbone's contextual
// motion embedding (CME) and the timestep:
//   h = in_proj(x_t);  c = cond_proj(CME) + time_fc2(SiLU(time_fc1(sinusoidal(t, 128))))
//   per block: h += fc2(SiLU(fc1(LN(h) + c)));  x0 = out_proj(ln_out(h))
// sinusoidal(t, D) = [sin(t f_i), cos(t f_i)] with f_i = 10000^(-i / (D/2)), i < D/2.
// Tensor names under "denoiser.": in_proj, cond_proj, time_fc1, time_fc2, blocks.{i}.{ln,fc1,fc2},
// ln_out, out_proj, traj_mean (dof), traj_std (dof). Metadata: denoiser.blocks, denoiser.width,
// denoiser.dof, denoiser.frames (8), denoiser.time_dim (128); backbone.width is the CME size.
#include <vector>

#include "model/layers.hpp"
#include "model/weight_reader.hpp"

namespace unihm {

struct DenoiserConfig {
  int dof = 6, frames = 8, width = 512, blocks = 5, cond_dim = 512, time_dim = 128;
  int chunk() const { return frames * dof; }
};

// Per-call buffers, reused across steps so the inner loop allocates nothing.
struct DenoiserWork {
  RowMatrixF h, ln, a, b;
};

class Denoiser {
 public:
  static Denoiser load(const WeightReader& reader, int cond_dim);  // reader prefix "denoiser."
  const DenoiserConfig& config() const { return config_; }
  const Eigen::RowVectorXf& traj_mean() const { return traj_mean_; }
  const Eigen::RowVectorXf& traj_std() const { return traj_std_; }

  // The timestep embedding time_fc2(SiLU(time_fc1(sinusoidal(t)))) (1, width): constant per t, so a
  // sampler computes it once per DDIM step.
  Eigen::RowVectorXf time_embedding(int t) const;
  // cond_proj(cme) (rows, width): constant over a chunk's DDIM steps.
  void condition(const Eigen::Ref<const RowMatrixF>& cme, RowMatrixF& out) const;
  // x0 (rows, chunk) from x_t (1 or rows, chunk; one row is shared by every condition row), the
  // projected condition (rows, width) and a time embedding (1, width).
  void predict(const Eigen::Ref<const RowMatrixF>& x_t, const Eigen::Ref<const RowMatrixF>& cond,
               const Eigen::Ref<const Eigen::RowVectorXf>& time_emb, RowMatrixF& x0, DenoiserWork& work) const;

 private:
  struct Block {
    nn::LayerNorm ln;
    nn::Linear fc1, fc2;
  };
  DenoiserConfig config_;
  nn::Linear in_proj_, cond_proj_, time_fc1_, time_fc2_, out_proj_;
  std::vector<Block> blocks_;
  nn::LayerNorm ln_out_;
  Eigen::RowVectorXf traj_mean_, traj_std_;
};

// [sin(t f_i), cos(t f_i)], f_i = 10000^(-i / (dim/2)), computed in double.
Eigen::RowVectorXf sinusoidal_embedding(double t, int dim);

}  // namespace unihm
