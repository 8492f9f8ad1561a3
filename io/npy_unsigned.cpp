// Unsigned dtypes reinterpreted before the evaluator's .npy parser; selective .npz member reads.
#include "io/npy_unsigned.hpp"

#include <algorithm>
#include <cstring>

#include "io/input_limits.hpp"
#include "io/zip_reader.hpp"

namespace unihm {
namespace {

// Rewrites the descr in place (same length, so the header size stays valid).
void reinterpret_unsigned(std::vector<std::uint8_t>& bytes) {
  const std::size_t limit = std::min<std::size_t>(bytes.size(), 4096);
  const std::string head(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(limit));
  const std::string tag = "'descr': '";
  const std::size_t at = head.find(tag);
  if (at == std::string::npos || at + tag.size() + 3 > head.size()) return;
  const std::size_t d = at + tag.size();
  const std::string descr = head.substr(d, 3);
  const char* replacement = descr == "|u1" ? "|b1" : descr == "<u4" ? "<i4" : descr == "<u8" ? "<i8" : nullptr;
  if (replacement != nullptr && head[d + 3] == '\'') std::memcpy(bytes.data() + d, replacement, 3);
}

}  // namespace

NpyArray load_npy_unsigned_ok(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_input_bytes(path);
  reinterpret_unsigned(bytes);
  return parse_npy(bytes.data(), bytes.size(), path, "");
}

std::map<std::string, NpyArray> load_npz_members(const std::string& path, const std::vector<std::string>& keys) {
  ZipReader zip(path);
  std::map<std::string, NpyArray> out;
  for (const auto& key : keys) {
    auto index = zip.find(key + ".npy");
    if (!index) index = zip.find(key);
    if (!index) continue;
    std::vector<std::uint8_t> bytes = zip.read(*index, key);
    reinterpret_unsigned(bytes);
    out.emplace(key, parse_npy(bytes.data(), bytes.size(), path, key));
  }
  return out;
}

}  // namespace unihm
