// Unsigned dtypes reinterpreted before the evaluator's .npy parser; selective .npz member reads.
#include "io/npy_unsigned.hpp"

#include <fmt/format.h>
#include <zip.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>

#include "io/input_error.hpp"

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

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "file not found");
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw InputError(path, "", "cannot read");
  return bytes;
}

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};

std::vector<std::uint8_t> read_member(zip_t* z, const std::string& name, const std::string& path,
                                      const std::string& key, bool* found) {
  zip_stat_t st;
  zip_stat_init(&st);
  *found = zip_stat(z, name.c_str(), 0, &st) == 0;
  if (!*found) return {};
  zip_file_t* f = zip_fopen(z, name.c_str(), 0);
  if (f == nullptr) throw InputError(path, key, fmt::format("cannot read member: {}", zip_strerror(z)));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(st.size));
  const zip_int64_t got = bytes.empty() ? 0 : zip_fread(f, bytes.data(), st.size);
  const int closed = zip_fclose(f);
  if (got < 0 || static_cast<zip_uint64_t>(got) != st.size || closed != 0)
    throw InputError(path, key, "member truncated or corrupt");
  return bytes;
}

}  // namespace

NpyArray load_npy_unsigned_ok(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file(path);
  reinterpret_unsigned(bytes);
  return parse_npy(bytes.data(), bytes.size(), path, "");
}

std::map<std::string, NpyArray> load_npz_members(const std::string& path, const std::vector<std::string>& keys) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "file not found");
  int code = 0;
  std::unique_ptr<zip_t, ZipCloser> z(zip_open(path.c_str(), ZIP_RDONLY, &code));
  if (!z) throw InputError(path, "", "cannot open as .npz (not a zip archive, or truncated)");
  std::map<std::string, NpyArray> out;
  for (const auto& key : keys) {
    bool found = false;
    std::vector<std::uint8_t> bytes = read_member(z.get(), key + ".npy", path, key, &found);
    if (!found) bytes = read_member(z.get(), key, path, key, &found);
    if (!found) continue;
    reinterpret_unsigned(bytes);
    out.emplace(key, parse_npy(bytes.data(), bytes.size(), path, key));
  }
  return out;
}

}  // namespace unihm
