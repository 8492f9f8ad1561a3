// Lookup-free quantisation: sign -> bits -> index and back (see lfq.hpp).
#include "model/lfq.hpp"

#include <stdexcept>

namespace unihm {

LfqBitOrder parse_lfq_bit_order(const std::string& name) {
  if (name == "lsb_first") return LfqBitOrder::LsbFirst;
  if (name == "msb_first") return LfqBitOrder::MsbFirst;
  throw std::invalid_argument("LFQ bit order '" + name + "' is neither 'lsb_first' nor 'msb_first'");
}

const char* lfq_bit_order_name(LfqBitOrder order) {
  return order == LfqBitOrder::LsbFirst ? "lsb_first" : "msb_first";
}

LfqQuantizer::LfqQuantizer(int code_dim, LfqBitOrder order) : code_dim_(code_dim), order_(order) {
  if (code_dim < 1 || code_dim > 62)
    throw std::invalid_argument("LFQ code_dim " + std::to_string(code_dim) + " is outside [1, 62]");
}

std::int64_t LfqQuantizer::weight_of(int dim) const {
  return std::int64_t{1} << (order_ == LfqBitOrder::LsbFirst ? dim : code_dim_ - 1 - dim);
}

void LfqQuantizer::check_width(Eigen::Index cols) const {
  if (cols != code_dim_)
    throw std::invalid_argument("LFQ: latent has " + std::to_string(cols) + " columns, expected code_dim " +
                                std::to_string(code_dim_));
}

std::vector<std::int64_t> LfqQuantizer::indices(const Eigen::Ref<const RowMatrixF>& latent) const {
  check_width(latent.cols());
  std::vector<std::int64_t> out(static_cast<std::size_t>(latent.rows()), 0);
  for (Eigen::Index r = 0; r < latent.rows(); ++r)
    for (int d = 0; d < code_dim_; ++d)
      if (latent(r, d) > 0.0f) out[static_cast<std::size_t>(r)] += weight_of(d);  // NaN and 0 -> bit 0
  return out;
}

RowMatrixF LfqQuantizer::codes(const std::vector<std::int64_t>& indices) const {
  RowMatrixF out(static_cast<Eigen::Index>(indices.size()), code_dim_);
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const std::int64_t idx = indices[i];
    if (idx < 0 || idx >= num_codes())
      throw std::invalid_argument("LFQ: token " + std::to_string(i) + " = " + std::to_string(idx) +
                                  " is outside [0, " + std::to_string(num_codes()) + ")");
    for (int d = 0; d < code_dim_; ++d)
      out(static_cast<Eigen::Index>(i), d) = (idx & weight_of(d)) ? 1.0f : -1.0f;
  }
  return out;
}

RowMatrixF LfqQuantizer::quantize(const Eigen::Ref<const RowMatrixF>& latent) const {
  check_width(latent.cols());
  return latent.unaryExpr([](float z) { return z > 0.0f ? 1.0f : -1.0f; });
}

}  // namespace unihm
