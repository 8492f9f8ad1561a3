// numpy .npz archives through libzip: every member is read fully and parsed as .npy.
#include "io/npz.hpp"

#include <fmt/format.h>
#include <zip.h>

#include "io/input_error.hpp"
#include "io/temp_file.hpp"
#include "io/zip_reader.hpp"

namespace unihm {
namespace {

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
void write_empty_archive(TempFileBeside& temp) {
  static const std::uint8_t eocd[22] = {0x50, 0x4b, 0x05, 0x06};
  temp.write(eocd, sizeof eocd);
}

}  // namespace

NpzArchive load_npz(const std::string& path) {
  ZipReader zip(path);
  NpzArchive out;
  for (std::uint64_t i = 0; i < zip.count(); ++i) {
    const ZipEntry e = zip.entry(i);
    if (e.is_folder) continue;
    const std::string key = key_of(e.name);
    if (out.count(key)) throw InputError(path, key, "appears twice in the archive");
    const std::vector<std::uint8_t> bytes = zip.read(i, key);
    out.emplace(key, parse_npy(bytes.data(), bytes.size(), path, key));
  }
  return out;
}

void save_npz(const std::string& path, const NpzArchive& arrays, bool compress) {
  // libzip writes through its own exclusive temporary file and renames it onto ours.
  TempFileBeside temp(path);
  if (arrays.empty())
    write_empty_archive(temp);
  else
    write_archive(temp.name(), path, arrays, compress);
  temp.commit();
}

}  // namespace unihm
