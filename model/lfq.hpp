#pragma once
// Lookup-free quantisation (LFQ, Yu et al. 2023 "MAGVIT-v2"): each latent dimension is quantised to
// +1 if z > 0 else -1 (so exactly 0 maps to -1), the bits b_d = (z_d > 0) form the token index
//   lsb_first: index = sum_d b_d 2^d          msb_first: index = sum_d b_d 2^(D-1-d)
// and an index maps back to its code vector of +-1. No codebook is stored: the code of index i is
// implied by its bits. Which dimension is the least significant differs between LFQ libraries, so
// the order is a parameter (weight-file metadata "vae.bit_order").
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/layers.hpp"

namespace unihm {

enum class LfqBitOrder { LsbFirst, MsbFirst };

// "lsb_first" / "msb_first"; anything else throws std::invalid_argument naming the value.
LfqBitOrder parse_lfq_bit_order(const std::string& name);
const char* lfq_bit_order_name(LfqBitOrder order);

class LfqQuantizer {
 public:
  // code_dim in [1, 62] (indices fit an int64); throws std::invalid_argument otherwise.
  LfqQuantizer(int code_dim, LfqBitOrder order);

  int code_dim() const { return code_dim_; }
  std::int64_t num_codes() const { return std::int64_t{1} << code_dim_; }
  LfqBitOrder bit_order() const { return order_; }

  // One index per row of `latent` (rows, code_dim); a wrong column count throws std::invalid_argument.
  std::vector<std::int64_t> indices(const Eigen::Ref<const RowMatrixF>& latent) const;
  // The +-1 code vectors (n, code_dim) of `indices`; an index outside [0, num_codes) throws
  // std::invalid_argument naming its position and value.
  RowMatrixF codes(const std::vector<std::int64_t>& indices) const;
  // Quantised latent sign(z) with 0 -> -1, same shape as `latent`.
  RowMatrixF quantize(const Eigen::Ref<const RowMatrixF>& latent) const;

 private:
  std::int64_t weight_of(int dim) const;  // 2^d or 2^(D-1-d)
  void check_width(Eigen::Index cols) const;
  int code_dim_;
  LfqBitOrder order_;
};

}  // namespace unihm
