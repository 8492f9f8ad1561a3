#pragma once
// The UniHM LFQ-VAE (docs/protocol.md 6): a 1-D convolutional motion VAE with residual blocks, one
// self-attention layer at the lowest resolution, `stages` stride-2 down / up-sampling stages
// (2^stages frames per token) and a lookup-free quantiser (model/lfq.hpp).
//
// The paper gives only the outline; the design (recorded here and in the weight file's metadata, so
// another configuration loads too) is a T2M-GPT-like VQ motion VAE, time-major, channel c_s = width x
// multipliers[s]:
//   encoder: (x - mean) / std -> act(in_conv k3) -> per stage s: down k4 s2 p1 (-> c_s),
//            res_blocks x ResBlock(c_s) -> [x += MHA(LayerNorm(x))] -> out_conv k3 -> z (T/8, code_dim)
//   decoder: codes (K, code_dim) -> act(in_conv k3) (-> c_last) -> [x += MHA(LayerNorm(x))] -> per
//            stage i (lowest resolution first, s = stages-1-i): res_blocks x ResBlock(c_s), nearest
//            upsampling x2, up_conv k3 (-> c_{s-1}, c_0 for s = 0) -> act(out_conv1 k3) -> out_conv2 k3
//            -> x std + mean (8K, input_dim)
//   ResBlock (pre-activation): x + conv2_k1(act(conv1_k3_dilated(act(x)))), block j of a stage has
//            dilation dilation_growth^(res_blocks-1-j) (largest first, as T2M-GPT's reverse_dilation).
//   Attention: nn.MultiheadAttention (batch_first, attention_heads heads, 0 = no attention layer),
//            pre-LayerNorm over channels (per frame; LayerNorm rather than GroupNorm because the
//            activations are time-major and layers.hpp has it), no positional encoding.
// Tensor names under the prefix (default "vae."), PyTorch state-dict names of model/reference/lfq_vae.py:
//   mean, std (input_dim); encoder.in_conv, encoder.stages.{s}.down, encoder.stages.{s}.blocks.{j}.conv1
//   / .conv2, encoder.attn_norm, encoder.attn, encoder.out_conv; decoder.in_conv, decoder.attn_norm,
//   decoder.attn, decoder.stages.{i}.blocks.{j}.conv1 / .conv2, decoder.stages.{i}.up_conv,
//   decoder.out_conv1, decoder.out_conv2 (each conv .weight (out, in, k) and .bias).
// Metadata (keys prefix + name): required input_dim, width, multipliers ("1,2,4"), res_blocks,
//   attention_heads, code_dim; optional dilation_growth (3), activation ("relu" | "silu" | "gelu"),
//   bit_order ("lsb_first" | "msb_first", default lsb_first), attention_norm ("layernorm", the only
//   one), frames_per_token and codes (checked against 2^stages and 2^code_dim when present).
// Every missing / mis-shaped / unexpected tensor or bad metadata value is a WeightFileError.
// Deterministic: same input => bit-identical output whatever the OpenMP thread count.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/layers.hpp"
#include "model/lfq.hpp"
#include "model/safetensors.hpp"

namespace unihm {

struct LfqVaeConfig {
  int input_dim = 63;
  int width = 128;
  std::vector<int> multipliers{1, 2, 4};  // one per stride-2 stage
  int res_blocks = 2;
  int dilation_growth = 3;
  int attention_heads = 8;  // 0: no attention layer
  int code_dim = 13;
  LfqBitOrder bit_order = LfqBitOrder::LsbFirst;
  std::string activation = "relu";
  int stages() const { return static_cast<int>(multipliers.size()); }
  int frames_per_token() const { return 1 << stages(); }
  int channels(int stage) const { return width * multipliers[static_cast<std::size_t>(stage)]; }
};

class LfqVae {
 public:
  // Reads the configuration from metadata and every tensor under `prefix`; throws WeightFileError.
  static LfqVae load(const SafetensorsFile& file, const std::string& prefix = "vae.");

  const LfqVaeConfig& config() const;
  const LfqQuantizer& quantizer() const;
  int input_dim() const { return config().input_dim; }
  int code_dim() const { return config().code_dim; }
  std::int64_t num_codes() const { return quantizer().num_codes(); }
  int frames_per_token() const { return config().frames_per_token(); }

  // Pre-quantisation latent (T / frames_per_token, code_dim) of a motion (T, input_dim) in the
  // original (un-normalised) units. T must be a positive multiple of frames_per_token and the values
  // finite, else std::invalid_argument.
  RowMatrixF encode_latent(const Eigen::Ref<const RowMatrixF>& motion) const;
  // Token indices of a motion (the quantised encode_latent).
  std::vector<std::int64_t> encode(const Eigen::Ref<const RowMatrixF>& motion) const;
  // Motion (frames_per_token x K, input_dim) of K tokens; a token outside [0, num_codes) throws
  // std::invalid_argument.
  RowMatrixF decode(const std::vector<std::int64_t>& tokens) const;
  // The decoder on code vectors (K, code_dim) (normally +-1 from the quantiser).
  RowMatrixF decode_codes(const Eigen::Ref<const RowMatrixF>& codes) const;

  struct Networks;  // encoder and decoder weights (lfq_vae.cpp)

 private:
  explicit LfqVae(std::shared_ptr<const Networks> net) : net_(std::move(net)) {}
  std::shared_ptr<const Networks> net_;
};

}  // namespace unihm
