#include "io/temp_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>

#include "io/input_error.hpp"

namespace unihm {

TempFileBeside::TempFileBeside(const std::string& target) : target_(target) {
  std::random_device rd;
  for (int attempt = 0; attempt < 64 && fd_ < 0; ++attempt) {
    name_ = fmt::format("{}.tmp-{:08x}{:08x}", target, rd(), rd());
    // O_EXCL: fails on any existing name, a symbolic link included; 0666 & ~umask as any new file.
    fd_ = ::open(name_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST)
      throw InputError(target, "", fmt::format("cannot create a temporary file beside it: {}", std::strerror(errno)));
  }
  if (fd_ < 0) throw InputError(target, "", "cannot create a temporary file beside it: every name taken");
}

TempFileBeside::~TempFileBeside() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) ::unlink(name_.c_str());
}

void TempFileBeside::write(const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(target_, "", fmt::format("write failed: {}", std::strerror(errno)));
    p += n;
    size -= static_cast<std::size_t>(n);
  }
}

void TempFileBeside::close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw InputError(target_, "", fmt::format("write failed: {}", std::strerror(errno)));
}

void TempFileBeside::commit() {
  close();
  if (std::rename(name_.c_str(), target_.c_str()) != 0)
    throw InputError(target_, "", fmt::format("cannot move the finished file into place: {}", std::strerror(errno)));
  committed_ = true;
}

void write_file_atomically(const std::string& path, const void* data, std::size_t size) {
  TempFileBeside tmp(path);
  tmp.write(data, size);
  tmp.commit();
}

}  // namespace unihm
