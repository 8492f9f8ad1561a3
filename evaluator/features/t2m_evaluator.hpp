#pragma once
// The Guo et al. (2022) text-to-motion evaluator networks (docs/protocol.md 1.7) in plain C++: a struct
// of named weight matrices read from one safetensors file (tools/convert_t2m_evaluator.py writes it
// from text_mot_match/model/finest.tar) and forward functions that read top to bottom.
//
//   movement_encoder  Conv1d(D-4 -> Hc, k4 s2 p1) -> LeakyReLU(0.2) -> Conv1d(Hc -> M, k4 s2 p1)
//                     -> LeakyReLU(0.2) -> Linear(M -> M) per step (4 frames per step)
//   motion_encoder    Linear(M -> Hm) -> bidirectional GRU(Hm), packed over L/4 steps, learned
//                     initial state -> [h_fwd, h_bwd] -> Linear(2Hm -> Hm) -> LayerNorm -> LeakyReLU
//                     -> Linear(Hm -> E)
//   text_encoder      word + Linear(P -> W)(POS one-hot) -> Linear(W -> Ht) -> bidirectional GRU(Ht)
//                     packed over sentence lengths -> same head -> E
//
// Tensor names are "<module>.<state-dict key>" of finest.tar (movement_encoder.main.0.weight, ...);
// every width is read from the weight shapes, so smaller configurations load too. Optional
// meta.mean / meta.std (D,) are the evaluator's normalisation statistics (not HumanML3D's).
//
// Outputs are in INPUT ORDER: row i embeds motion (or sentence) i. The reference script
// (EvaluatorModelWrapper.get_co_embeddings) sorts a batch by motion length, descending, and
// returns the embeddings in that sorted order; callers comparing against it must undo that.
//
// Deterministic: the same inputs give bit-identical outputs whatever the OpenMP thread count and
// whatever else is in the batch (every product is a packed_linear one: each output one FMA chain).
#include <cstdint>
#include <string>
#include <vector>

#include "evaluator/features/packed_linear.hpp"
#include "metrics/matrix_types.hpp"

namespace unihm {

class T2MEvaluator {
 public:
  // Reads and checks every tensor; throws WeightFileError (model/safetensors.hpp) naming the file
  // and the tensor that is missing or mis-shaped.
  static T2MEvaluator load(const std::string& path);

  const std::string& path() const { return path_; }
  int feature_dim() const { return feature_dim_; }      // D: conv in-channels + 4 (263)
  int embedding_dim() const { return embedding_dim_; }  // E (512)
  int word_dim() const { return word_dim_; }            // W (300)
  int pos_dim() const { return pos_dim_; }              // P (15)
  bool has_normalization() const { return !mean_.empty(); }
  const std::vector<float>& mean() const { return mean_; }  // empty when the file has none
  const std::vector<float>& std() const { return std_; }

  // features: (n, t, feature_dim) C order, ALREADY normalised with mean()/std(). Motion i has
  // lengths[i] valid frames (1 <= lengths[i] <= min(t, padded_length); the reference uses multiples
  // of 4 and feeds floor(lengths[i] / 4) >= 1 GRU steps). Computes exactly what the reference does on
  // the (n, padded_length, D) batch zero-padded in normalised space: frames at or past lengths[i] are
  // read as zeros whatever the buffer holds, the last 4 dims (foot contacts) are dropped, and the
  // convolutions see that padding and their own zero padding at the end of the padded batch (the last
  // step reads 3 frames past the valid length). Only the conv outputs the GRU consumes are computed.
  // Returns (n, embedding_dim), row i = motion i (input order, see above). Throws
  // std::invalid_argument on bad lengths.
  RowMatrixF motion_embeddings(const float* features, std::int64_t n, std::int64_t t,
                               const std::vector<std::int64_t>& lengths,
                               std::int64_t padded_length = 196) const;

  // word_vectors (n, words, word_dim), pos_onehot (n, words, pos_dim), C order; sentence i uses its
  // first sent_lengths[i] tokens (1..words, sos..eos). Returns (n, embedding_dim) in input order.
  RowMatrixF text_embeddings(const float* word_vectors, const float* pos_onehot, std::int64_t n,
                             std::int64_t words, const std::vector<std::int64_t>& sent_lengths) const;

  // y = x W^T + b for a PyTorch nn.Linear (W is (out, in)).
  struct Linear {
    RowMatrixF weight;            // (out, in)
    Eigen::RowVectorXf bias;      // (out)
    PackedMatrix packed;          // weight as the kernel streams it (filled by load)
    int in() const { return static_cast<int>(weight.cols()); }
    int out() const { return static_cast<int>(weight.rows()); }
  };
  // A bidirectional single-layer PyTorch GRU with a learned initial state per direction.
  struct BiGRU {
    int hidden = 0;
    Linear input;  // both directions' W_ih stacked: (6H, in); rows [0,3H) forward, [3H,6H) reverse
    PackedMatrix ih_packed[2];  // each direction's (3H, in) rows of input.weight packed (filled by load)
    // Per direction d and hidden-unit block b: the rows {r, z, n} x block of W_hh, (3 Bb, H), and
    // their biases; the recurrence runs the blocks in parallel.
    std::vector<RowMatrixF> hh_block[2];
    std::vector<Eigen::RowVectorXf> hh_bias_block[2];
    std::vector<PackedMatrix> hh_packed[2];  // hh_block packed (filled by load)
    Eigen::RowVectorXf h0[2];  // learned initial state `hidden` (2, 1, H)
  };
  struct Head {  // Linear(2H -> H) -> LayerNorm(H, eps 1e-5) -> LeakyReLU(0.2) -> Linear(H -> E)
    Linear fc0;
    Eigen::RowVectorXf ln_weight, ln_bias;
    Linear fc3;
  };

 private:
  void pack_kernels();  // fills Linear::packed, BiGRU::ih_packed and BiGRU::hh_packed from the weights

  std::string path_;
  int feature_dim_ = 0, embedding_dim_ = 0, word_dim_ = 0, pos_dim_ = 0;
  std::vector<float> mean_, std_;

  // movement_encoder: conv weights re-laid as (out, 4 * in) with column k * in + c = W[:, c, k]
  Linear conv1_, conv2_, movement_out_;
  // motion_encoder
  Linear motion_input_;
  BiGRU motion_gru_;
  Head motion_head_;
  // text_encoder
  Linear pos_emb_, text_input_;
  BiGRU text_gru_;
  Head text_head_;
};

}  // namespace unihm
