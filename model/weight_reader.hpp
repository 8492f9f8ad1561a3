#pragma once
// Reads the tensors of one network from a safetensors file by their PyTorch state-dict names (with a
// prefix such as "backbone."), checking shapes, and its hyperparameters from `__metadata__`.
// Every missing or mis-shaped tensor or metadata value is a WeightFileError naming file and key.
#include <string>

#include "model/layers.hpp"
#include "model/safetensors.hpp"

namespace unihm {

class WeightReader {
 public:
  WeightReader(const SafetensorsFile& file, std::string prefix) : file_(file), prefix_(std::move(prefix)) {}
  WeightReader child(const std::string& name) const { return WeightReader(file_, prefix_ + name + "."); }
  const SafetensorsFile& file() const { return file_; }
  const std::string& prefix() const { return prefix_; }
  bool has(const std::string& name) const { return file_.has(prefix_ + name); }

  RowMatrixF matrix(const std::string& name, int rows, int cols) const;  // -1 = any extent
  Eigen::RowVectorXf vector(const std::string& name, int size) const;
  std::vector<float> values(const std::string& name, const std::vector<std::int64_t>& shape) const;
  // name.weight/.bias; a 16-bit stored weight also keeps its bits (nn::Linear::weight_half).
  nn::Linear linear(const std::string& name, int in, int out, bool bias = true) const;
  nn::LayerNorm layer_norm(const std::string& name, int dim, float eps = 1e-5f) const;
  nn::Conv1d conv1d(const std::string& name, int in, int out, int kernel, int stride, int padding,
                    bool bias = true) const;
  // nn.MultiheadAttention: name.in_proj_weight/in_proj_bias, name.out_proj.weight/bias.
  nn::MultiHeadAttention attention(const std::string& name, int width, int heads) const;

  // Metadata "<key>" (not prefixed: keys are global, e.g. "backbone.layers"); fallback when absent.
  int meta_int(const std::string& key, int fallback) const;
  float meta_float(const std::string& key, float fallback) const;
  std::string meta_string(const std::string& key, const std::string& fallback) const;
  int meta_int(const std::string& key) const;  // required

 private:
  const SafetensorsFile& file_;
  std::string prefix_;
};

}  // namespace unihm
