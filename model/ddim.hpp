#pragma once
// DDIM (Song et al. 2021) with an x0-predicting network, eta = 0 (deterministic after x_T):
//   betas: "scaled_linear" = linspace(sqrt(beta_start), sqrt(beta_end), train_steps)^2 (in double),
//   alpha_bar_t = prod_{s<=t} (1 - beta_s); timesteps t_i = (steps-1-i) * (train_steps / steps) +
//   offset (1000 / 20 / offset 1: 951, 901, ..., 1); the step after t_i goes to t_i - ratio with
//   alpha_bar = 1 below zero ("set_alpha_to_one": the last step returns x0 itself).
//   eps = (x_t - sqrt(ab_t) x0) / sqrt(1 - ab_t); x_prev = sqrt(ab_prev) x0 + sqrt(1 - ab_prev) eps
//       = x0_coef x0 + xt_coef x_t   (both coefficients computed in double, applied in float32).
#include <vector>

namespace unihm {

struct DdimConfig {
  int train_steps = 1000;
  int steps = 20;
  int offset = 1;
  double beta_start = 0.00085, beta_end = 0.012;
};

struct DdimStep {
  int t = 0;                   // timestep the network sees
  double alpha_bar = 0, alpha_bar_prev = 0;
  float x0_coef = 0, xt_coef = 0;  // x_prev = x0_coef x0 + xt_coef x_t
};

class DdimSchedule {
 public:
  explicit DdimSchedule(const DdimConfig& config = {});  // throws std::invalid_argument on bad values
  const DdimConfig& config() const { return config_; }
  const std::vector<double>& alphas_cumprod() const { return alphas_cumprod_; }  // (train_steps)
  const std::vector<DdimStep>& steps() const { return steps_; }                  // noisiest first

 private:
  DdimConfig config_;
  std::vector<double> alphas_cumprod_;
  std::vector<DdimStep> steps_;
};

}  // namespace unihm
