// The x0-predicting MLP denoiser (see denoiser.hpp).
#include "model/denoiser.hpp"

#include "model/few_rows_linear.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace unihm {

Eigen::RowVectorXf sinusoidal_embedding(double t, int dim) {
  if (dim <= 0 || dim % 2 != 0) throw std::invalid_argument("sinusoidal_embedding: dim must be even and positive");
  const int half = dim / 2;
  Eigen::RowVectorXf e(dim);
  for (int i = 0; i < half; ++i) {
    const double f = std::exp(-std::log(10000.0) * i / half);
    e[i] = static_cast<float>(std::sin(t * f));
    e[half + i] = static_cast<float>(std::cos(t * f));
  }
  return e;
}

Denoiser Denoiser::load(const WeightReader& r, int cond_dim) {
  Denoiser d;
  DenoiserConfig& c = d.config_;
  c.dof = r.meta_int("denoiser.dof", 6);
  c.frames = r.meta_int("denoiser.frames", 8);
  c.width = r.meta_int("denoiser.width", 512);
  c.blocks = r.meta_int("denoiser.blocks", 5);
  c.time_dim = r.meta_int("denoiser.time_dim", 128);
  c.cond_dim = cond_dim;
  if (c.dof <= 0 || c.frames <= 0 || c.width <= 0 || c.blocks < 0 || c.time_dim <= 0 || c.time_dim % 2)
    throw WeightFileError(r.file().path(), "", "metadata denoiser.* has a non-positive size or an odd time_dim");
  d.in_proj_ = r.linear("in_proj", c.chunk(), c.width);
  d.cond_proj_ = r.linear("cond_proj", cond_dim, c.width);
  d.time_fc1_ = r.linear("time_fc1", c.time_dim, c.width);
  d.time_fc2_ = r.linear("time_fc2", c.width, c.width);
  for (int i = 0; i < c.blocks; ++i) {
    const WeightReader b = r.child("blocks." + std::to_string(i));
    d.blocks_.push_back({b.layer_norm("ln", c.width), b.linear("fc1", c.width, c.width), b.linear("fc2", c.width, c.width)});
  }
  d.ln_out_ = r.layer_norm("ln_out", c.width);
  d.out_proj_ = r.linear("out_proj", c.width, c.chunk());
  d.traj_mean_ = r.vector("traj_mean", c.dof);
  d.traj_std_ = r.vector("traj_std", c.dof);
  if ((d.traj_std_.array() <= 0).any() || !d.traj_std_.allFinite())
    throw WeightFileError(r.file().path(), r.prefix() + "traj_std", "must be positive and finite");
  return d;
}

Eigen::RowVectorXf Denoiser::time_embedding(int t) const {
  RowMatrixF e = time_fc1_(sinusoidal_embedding(t, config_.time_dim));
  nn::silu(e);
  return time_fc2_(e);
}

void Denoiser::condition(const Eigen::Ref<const RowMatrixF>& cme, RowMatrixF& out) const {
  few_rows_forward(cond_proj_, cme, out);
}

void Denoiser::predict(const Eigen::Ref<const RowMatrixF>& x_t, const Eigen::Ref<const RowMatrixF>& cond,
                       const Eigen::Ref<const Eigen::RowVectorXf>& time_emb, RowMatrixF& x0,
                       DenoiserWork& w) const {
  const Eigen::Index rows = cond.rows();
  if (x_t.rows() != 1 && x_t.rows() != rows)
    throw std::invalid_argument("Denoiser: x_t has " + std::to_string(x_t.rows()) + " rows for " +
                                std::to_string(rows) + " conditions");
  few_rows_forward(in_proj_, x_t, w.a);
  w.h.resize(rows, config_.width);
  if (x_t.rows() == 1) w.h.rowwise() = w.a.row(0);  // one noisy chunk, several conditions (CFG)
  else w.h = w.a;
  w.b.resize(rows, config_.width);
  w.b = cond;
  w.b.rowwise() += time_emb;  // c = cond + time, the same for every block
  for (const Block& blk : blocks_) {
    w.ln = w.h;
    blk.ln.apply(w.ln);
    w.ln += w.b;
    few_rows_forward(blk.fc1, w.ln, w.a);
    nn::silu(w.a);
    few_rows_forward(blk.fc2, w.a, w.ln);
    w.h += w.ln;
  }
  w.ln = w.h;
  ln_out_.apply(w.ln);
  few_rows_forward(out_proj_, w.ln, x0);
}

}  // namespace unihm
