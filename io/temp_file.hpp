#pragma once
// Write-then-rename outputs: a new file beside the target, created with O_CREAT|O_EXCL|O_NOFOLLOW
// under a random name (so a link planted in the folder is never followed or reused), renamed onto
// the target by commit(). Removed by the destructor unless committed. Errors are InputErrors
// naming the target.
#include <cstddef>
#include <string>

namespace unihm {

class TempFileBeside {
 public:
  explicit TempFileBeside(const std::string& target);
  TempFileBeside(const TempFileBeside&) = delete;
  TempFileBeside& operator=(const TempFileBeside&) = delete;
  ~TempFileBeside();

  const std::string& name() const { return name_; }
  void write(const void* data, std::size_t size);  // appends through the open descriptor
  void close();                                      // flushes and closes (commit() calls it)
  void commit();                                     // renames onto the target

 private:
  std::string target_, name_;
  int fd_ = -1;
  bool committed_ = false;
};

// The whole of `size` bytes at `path`, or nothing (the old file, if any, stays as it was).
void write_file_atomically(const std::string& path, const void* data, std::size_t size);

}  // namespace unihm
