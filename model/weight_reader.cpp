// Named, shape-checked tensors of one network (see weight_reader.hpp).
#include "model/weight_reader.hpp"

#include <cstdlib>
#include <cstring>

namespace unihm {

std::vector<float> WeightReader::values(const std::string& name, const std::vector<std::int64_t>& shape) const {
  file_.require(prefix_ + name, shape);
  return file_.to_float32(prefix_ + name);
}

RowMatrixF WeightReader::matrix(const std::string& name, int rows, int cols) const {
  const TensorInfo& info = file_.require(prefix_ + name, {rows, cols});
  const std::vector<float> v = file_.to_float32(prefix_ + name);
  return Eigen::Map<const RowMatrixF>(v.data(), info.shape[0], info.shape[1]);
}

Eigen::RowVectorXf WeightReader::vector(const std::string& name, int size) const {
  const TensorInfo& info = file_.require(prefix_ + name, {size});
  const std::vector<float> v = file_.to_float32(prefix_ + name);
  return Eigen::Map<const Eigen::RowVectorXf>(v.data(), info.shape[0]);
}

namespace {
// The raw 16-bit values of an F16 / BF16 tensor (already shape-checked), for nn::Linear::weight_half.
void keep_half_bits(const SafetensorsFile& file, const std::string& name, nn::Linear& l) {
  const TensorInfo& info = file.info(name);
  if (info.dtype != SafeDType::F16 && info.dtype != SafeDType::BF16) return;
  l.half_format = info.dtype == SafeDType::F16 ? nn::HalfFormat::f16 : nn::HalfFormat::bf16;
  l.weight_half.resize(static_cast<std::size_t>(info.numel()));
  std::memcpy(l.weight_half.data(), file.bytes(name), l.weight_half.size() * sizeof(std::uint16_t));  // little-endian host
}
}  // namespace

nn::Linear WeightReader::linear(const std::string& name, int in, int out, bool bias) const {
  nn::Linear l;
  l.weight = matrix(name + ".weight", out, in);
  if (bias) l.bias = vector(name + ".bias", static_cast<int>(l.weight.rows()));
  keep_half_bits(file_, prefix_ + name + ".weight", l);
  return l;
}

nn::LayerNorm WeightReader::layer_norm(const std::string& name, int dim, float eps) const {
  nn::LayerNorm n;
  n.weight = vector(name + ".weight", dim);
  n.bias = vector(name + ".bias", static_cast<int>(n.weight.size()));
  n.eps = eps;
  return n;
}

nn::Conv1d WeightReader::conv1d(const std::string& name, int in, int out, int kernel, int stride, int padding,
                                bool bias) const {
  const std::vector<float> w = values(name + ".weight", {out, in, kernel});
  std::vector<float> b;
  if (bias) b = values(name + ".bias", {out});
  return nn::Conv1d::from_torch(w.data(), out, in, kernel, bias ? b.data() : nullptr, stride, padding);
}

nn::MultiHeadAttention WeightReader::attention(const std::string& name, int width, int heads) const {
  if (heads <= 0 || width % heads != 0)
    throw WeightFileError(file_.path(), prefix_ + name,
                          "width " + std::to_string(width) + " is not divisible by " + std::to_string(heads) + " heads");
  nn::MultiHeadAttention a;
  a.in_proj.weight = matrix(name + ".in_proj_weight", 3 * width, width);
  a.in_proj.bias = vector(name + ".in_proj_bias", 3 * width);
  keep_half_bits(file_, prefix_ + name + ".in_proj_weight", a.in_proj);
  a.out_proj = linear(name + ".out_proj", width, width);
  a.heads = heads;
  return a;
}

std::string WeightReader::meta_string(const std::string& key, const std::string& fallback) const {
  const auto& meta = file_.metadata();
  const auto it = meta.find(key);
  return it == meta.end() ? fallback : it->second;
}

namespace {
[[noreturn]] void bad_meta(const std::string& file, const std::string& key, const std::string& value,
                           const char* what) {
  throw WeightFileError(file, "", "metadata '" + key + "' = '" + value + "' is not " + what);
}
}  // namespace

int WeightReader::meta_int(const std::string& key, int fallback) const {
  const auto& meta = file_.metadata();
  const auto it = meta.find(key);
  if (it == meta.end()) return fallback;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0') bad_meta(file_.path(), key, it->second, "an integer");
  return static_cast<int>(v);
}

int WeightReader::meta_int(const std::string& key) const {
  if (!file_.metadata().count(key)) throw WeightFileError(file_.path(), "", "metadata '" + key + "' is missing");
  return meta_int(key, 0);
}

float WeightReader::meta_float(const std::string& key, float fallback) const {
  const auto& meta = file_.metadata();
  const auto it = meta.find(key);
  if (it == meta.end()) return fallback;
  char* end = nullptr;
  const float v = std::strtof(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0') bad_meta(file_.path(), key, it->second, "a number");
  return v;
}

}  // namespace unihm
