#pragma once
// Reading zip archives (.npz) that other people made: every size the central directory declares is
// checked against the archive's real size, deflate's largest expansion and --max-input-bytes
// (io/input_limits.hpp) before a byte is allocated, and inflating stops one byte past the declared
// size. Every failure is an InputError naming the archive and the member.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct zip;

namespace unihm {

struct ZipEntry {
  std::string name;
  std::uint64_t size = 0;       // declared uncompressed size
  std::uint64_t comp_size = 0;  // declared compressed size
  bool is_folder = false;
};

std::string zip_error_text(int code);  // libzip's words for an error code

class ZipReader {
 public:
  explicit ZipReader(const std::string& path);  // read-only, consistency-checked open
  ZipReader(const ZipReader&) = delete;
  ZipReader& operator=(const ZipReader&) = delete;
  ~ZipReader();

  std::uint64_t count() const { return count_; }
  ZipEntry entry(std::uint64_t index) const;
  std::optional<std::uint64_t> find(const std::string& name) const;
  // The member's bytes; `key` labels errors. Sizes read from one archive count together against the cap.
  std::vector<std::uint8_t> read(std::uint64_t index, const std::string& key);

 private:
  void check_sizes(const ZipEntry& e, int method, const std::string& key) const;
  std::string path_;
  zip* z_ = nullptr;
  std::uint64_t count_ = 0, file_bytes_ = 0, read_bytes_ = 0;
};

}  // namespace unihm
