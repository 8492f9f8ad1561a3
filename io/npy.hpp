#pragma once
// numpy .npy arrays: C order, little-endian float32/float64/int32/int64/bool/unicode. Big-endian,
// Fortran order, object and other dtypes are rejected with an InputError naming the file and key.
#include <cstdint>
#include <string>
#include <vector>

namespace unihm {

enum class DType { float32, float64, int32, int64, boolean, unicode };

struct NpyArray {
  DType dtype = DType::float32;
  std::vector<std::int64_t> shape;
  int unicode_chars = 0;           // n of '<Un' (UTF-32 code units per element)
  std::vector<std::uint8_t> data;  // raw little-endian bytes, C order

  std::int64_t size() const;  // number of elements (1 for a 0-d array)
  std::size_t item_bytes() const;
  std::string dtype_name() const;  // numpy's descr, e.g. "<f4", "<U12"

  bool is_numeric() const { return dtype != DType::unicode; }
  bool is_integer() const { return dtype == DType::int32 || dtype == DType::int64; }
  bool is_floating() const { return dtype == DType::float32 || dtype == DType::float64; }

  // Typed copies; numeric ones convert from any numeric dtype (bool -> 0/1). Unicode -> UTF-8
  // (trailing NULs stripped). The wrong kind (a number from text, text from numbers) throws
  // std::invalid_argument.
  std::vector<float> to_float32() const;
  std::vector<double> to_float64() const;
  std::vector<std::int64_t> to_int64() const;
  std::vector<std::string> to_strings() const;

  static NpyArray from_float32(std::vector<std::int64_t> shape, const float* values);
  static NpyArray from_float64(std::vector<std::int64_t> shape, const double* values);
  static NpyArray from_int32(std::vector<std::int64_t> shape, const std::int32_t* values);
  static NpyArray from_int64(std::vector<std::int64_t> shape, const std::int64_t* values);
  static NpyArray from_bool(std::vector<std::int64_t> shape, const bool* values);
  // '<Un' with n the longest string in code points (at least 1, as numpy). Invalid UTF-8 -> U+FFFD.
  static NpyArray from_strings(std::vector<std::int64_t> shape, const std::vector<std::string>& utf8);
};

// `file` and `key` only label errors ("<file>: key '<key>': problem").
NpyArray parse_npy(const std::uint8_t* bytes, std::size_t size, const std::string& file,
                   const std::string& key);
std::vector<std::uint8_t> serialize_npy(const NpyArray& array);  // format version 1.0 (2.0 if needed)

NpyArray load_npy(const std::string& path);
// Writes to a temporary file beside `path` and renames it: a failure leaves nothing half-written.
void save_npy(const std::string& path, const NpyArray& array);

}  // namespace unihm
