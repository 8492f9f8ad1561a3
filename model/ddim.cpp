// The DDIM schedule and its per-step coefficients (see ddim.hpp).
#include "model/ddim.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace unihm {

DdimSchedule::DdimSchedule(const DdimConfig& c) : config_(c) {
  if (c.train_steps < 2 || c.steps < 1 || c.steps > c.train_steps || c.offset < 0 ||
      c.offset >= c.train_steps / c.steps)
    throw std::invalid_argument("DDIM: need 2 <= train_steps, 1 <= steps <= train_steps and 0 <= offset < "
                                "train_steps / steps (got " + std::to_string(c.train_steps) + ", " +
                                std::to_string(c.steps) + ", " + std::to_string(c.offset) + ")");
  if (!(c.beta_start > 0 && c.beta_end >= c.beta_start && c.beta_end < 1))
    throw std::invalid_argument("DDIM: need 0 < beta_start <= beta_end < 1");
  const double s0 = std::sqrt(c.beta_start), s1 = std::sqrt(c.beta_end);
  alphas_cumprod_.resize(static_cast<std::size_t>(c.train_steps));
  double prod = 1.0;
  for (int i = 0; i < c.train_steps; ++i) {
    const double s = s0 + (s1 - s0) * i / (c.train_steps - 1);
    prod *= 1.0 - s * s;
    alphas_cumprod_[static_cast<std::size_t>(i)] = prod;
  }
  const int ratio = c.train_steps / c.steps;
  for (int i = 0; i < c.steps; ++i) {
    DdimStep st;
    st.t = (c.steps - 1 - i) * ratio + c.offset;
    const int prev = st.t - ratio;
    st.alpha_bar = alphas_cumprod_[static_cast<std::size_t>(st.t)];
    st.alpha_bar_prev = prev >= 0 ? alphas_cumprod_[static_cast<std::size_t>(prev)] : 1.0;
    const double xt = std::sqrt(1.0 - st.alpha_bar_prev) / std::sqrt(1.0 - st.alpha_bar);
    st.xt_coef = static_cast<float>(xt);
    st.x0_coef = static_cast<float>(std::sqrt(st.alpha_bar_prev) - xt * std::sqrt(st.alpha_bar));
    steps_.push_back(st);
  }
}

}  // namespace unihm
