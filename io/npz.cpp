// numpy .npz archives through libzip: every member is read fully and parsed as .npy.
#include "io/npz.hpp"

#include <fmt/format.h>
#include <zip.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "io/input_error.hpp"

namespace unihm {
namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }  // read-only use: discard = close
};
using ZipPtr = std::unique_ptr<zip_t, ZipCloser>;

std::string zip_error_text(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

ZipPtr open_for_reading(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, "", "file not found");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "", "is a folder, not an .npz file");
  int code = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (z == nullptr) {
    char head[6] = {};
    std::ifstream(path, std::ios::binary).read(head, 6);
    const bool npy = std::memcmp(head, "\x93NUMPY", 6) == 0;  // np.save, e.g. of a results dict
    std::string why = code == ZIP_ER_NOZIP && npy
                          ? "a .npy file, not an .npz motion set; convert a system's results with `unihm-eval "
                            "convert` (MDM's pickled dict: unihm_eval.convert_mdm) or np.savez(joints=, lengths=, fps=)"
                      : code == ZIP_ER_NOZIP  ? "not a zip archive (not an .npz, or truncated)"
                      : code == ZIP_ER_INCONS ? "inconsistent zip archive (truncated or corrupt)"
                                              : zip_error_text(code);
    throw InputError(path, "", fmt::format("cannot open .npz: {}", why));
  }
  return ZipPtr(z);
}

std::vector<std::uint8_t> read_member(zip_t* z, zip_uint64_t index, const zip_stat_t& st,
                                      const std::string& path, const std::string& key) {
  zip_file_t* f = zip_fopen_index(z, index, 0);
  if (f == nullptr) throw InputError(path, key, fmt::format("cannot read member: {}", zip_strerror(z)));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(st.size));
  zip_int64_t got = bytes.empty() ? 0 : zip_fread(f, bytes.data(), st.size);
  // libzip checks the CRC when a read reaches the end: read once more, expecting nothing.
  std::uint8_t extra = 0;
  if (got >= 0 && static_cast<zip_uint64_t>(got) == st.size && zip_fread(f, &extra, 1) != 0) got = -1;
  std::string error = got < 0 ? zip_file_strerror(f) : "";
  // zip_fclose reports a CRC mismatch of a fully read member.
  int closed = zip_fclose(f);
  if (got < 0) throw InputError(path, key, fmt::format("cannot read member: {}", error));
  if (static_cast<zip_uint64_t>(got) != st.size)
    throw InputError(path, key, fmt::format("member truncated ({} of {} bytes)", got, st.size));
  if (closed != 0) throw InputError(path, key, fmt::format("member corrupt: {}", zip_error_text(closed)));
  return bytes;
}

std::string key_of(const std::string& member) {
  const std::string suffix = ".npy";
  if (member.size() > suffix.size() &&
      member.compare(member.size() - suffix.size(), suffix.size(), suffix) == 0)
    return member.substr(0, member.size() - suffix.size());
  return member;  // np.load keeps a name without the suffix as it is
}

void write_archive(const std::string& temp, const std::string& path, const NpzArchive& arrays,
                   bool compress) {
  int code = 0;
  zip_t* z = zip_open(temp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  if (z == nullptr) throw InputError(path, "", fmt::format("cannot write: {}", zip_error_text(code)));
  std::vector<std::vector<std::uint8_t>> buffers;  // must outlive zip_close
  buffers.reserve(arrays.size());
  auto fail = [&](const std::string& key) {
    std::string why = zip_strerror(z);
    zip_discard(z);
    throw InputError(path, key, fmt::format("cannot write: {}", why));
  };
  for (const auto& [key, array] : arrays) {
    buffers.push_back(serialize_npy(array));
    zip_source_t* src = zip_source_buffer(z, buffers.back().data(), buffers.back().size(), 0);
    if (src == nullptr) fail(key);
    zip_int64_t index = zip_file_add(z, (key + ".npy").c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(src);
      fail(key);
    }
    if (zip_set_file_compression(z, static_cast<zip_uint64_t>(index),
                                 compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0)
      fail(key);
  }
  if (zip_close(z) != 0) fail("");
}

// libzip writes no file for an archive without members; numpy's empty .npz is a bare
// end-of-central-directory record.
void write_empty_archive(const std::string& temp, const std::string& path) {
  static const std::uint8_t eocd[22] = {0x50, 0x4b, 0x05, 0x06};
  FILE* f = std::fopen(temp.c_str(), "wb");
  bool ok = f != nullptr && std::fwrite(eocd, 1, sizeof eocd, f) == sizeof eocd;
  if (f != nullptr) ok = std::fclose(f) == 0 && ok;
  if (!ok) throw InputError(path, "", "cannot write");
}

}  // namespace

NpzArchive load_npz(const std::string& path) {
  ZipPtr z = open_for_reading(path);
  zip_int64_t count = zip_get_num_entries(z.get(), 0);
  NpzArchive out;
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(z.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME) ||
        !(st.valid & ZIP_STAT_SIZE))
      throw InputError(path, "", fmt::format("cannot read zip entry {}: {}", i, zip_strerror(z.get())));
    std::string member = st.name;
    if (!member.empty() && member.back() == '/') continue;  // a folder entry
    std::string key = key_of(member);
    if (out.count(key)) throw InputError(path, key, "appears twice in the archive");
    std::vector<std::uint8_t> bytes = read_member(z.get(), static_cast<zip_uint64_t>(i), st, path, key);
    out.emplace(key, parse_npy(bytes.data(), bytes.size(), path, key));
  }
  return out;
}

void save_npz(const std::string& path, const NpzArchive& arrays, bool compress) {
  std::string temp = detail::temp_path_beside(path);
  try {
    if (arrays.empty())
      write_empty_archive(temp, path);
    else
      write_archive(temp, path, arrays, compress);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(temp, ec);
    throw;
  }
  detail::commit_temp(temp, path);
}

}  // namespace unihm
