#include "datnav/base/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

namespace datnav {
namespace {

// Writes all of `bytes` to `fd`; 0 or the errno of the failure.
int write_all(int fd, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

std::string describe_errno(int err) {
  std::string text = std::strerror(err);
  if (err == ENOSPC || err == EFBIG || err == EDQUOT) text += " (disk full)";
  return text;
}

std::string temporary_path(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

Expected<bool> commit_temporary(const std::string& temporary, const std::string& path) {
  const int fd = ::open(temporary.c_str(), O_RDONLY | O_CLOEXEC);
  int err = fd < 0 ? errno : 0;
  if (fd >= 0) {
    if (::fsync(fd) != 0) err = errno;
    ::close(fd);
  }
  if (err == 0 && std::rename(temporary.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    std::remove(temporary.c_str());
    return make_error(path, "cannot be written: " + describe_errno(err));
  }
  return true;
}

Expected<bool> write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string temporary = temporary_path(path);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return make_error(path, "cannot be written: " + describe_errno(errno));
  int err = write_all(fd, bytes);
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && std::rename(temporary.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    std::remove(temporary.c_str());
    return make_error(path, "cannot be written: " + describe_errno(err));
  }
  return true;
}

Expected<AppendFile> AppendFile::open(const std::string& path) {
  AppendFile f;
  f.path_ = path;
  struct stat info {};
  if (::stat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode))
    return make_error(path, "is not a regular file");
  f.fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (f.fd_ < 0) return make_error(path, "cannot be opened for writing: " + describe_errno(errno));
  if (::flock(f.fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err == EWOULDBLOCK)
      return make_error(path, "is being written by another process (locked); use another --out");
    return make_error(path, "cannot be locked: " + describe_errno(err));
  }
  return f;
}

AppendFile::AppendFile(AppendFile&& o) noexcept : fd_(o.fd_), path_(std::move(o.path_)) {
  o.fd_ = -1;
}

AppendFile& AppendFile::operator=(AppendFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    path_ = std::move(o.path_);
    o.fd_ = -1;
  }
  return *this;
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

Expected<bool> AppendFile::append(std::string_view bytes) {
  if (fd_ < 0) return make_error(path_, "is not open");
  const off_t before = ::lseek(fd_, 0, SEEK_END);
  const int err = write_all(fd_, bytes);
  if (err == 0) return true;
  // Cut off the part of this append that did reach the file: the file stays a
  // sequence of complete appends (a torn JSON line is never left behind).
  if (before >= 0 && ::ftruncate(fd_, before) != 0) {
    return make_error(path_, "write failed: " + describe_errno(err) +
                                 "; the partial last line could not be removed");
  }
  return make_error(path_, "write failed: " + describe_errno(err));
}

Expected<bool> AppendFile::close() {
  if (fd_ < 0) return true;
  int err = 0;
  if (::fsync(fd_) != 0 && errno != EINVAL) err = errno;
  if (::close(fd_) != 0 && err == 0) err = errno;
  fd_ = -1;
  if (err != 0) return make_error(path_, "close failed: " + describe_errno(err));
  return true;
}

Expected<std::string> find_model_file(const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos || name.find("..") != std::string::npos) {
    return make_error("", "bad built-in model name '" + name + "' (a file stem, e.g. encoder-cpu)");
  }
  std::vector<std::string> folders;
  if (const char* env = std::getenv("DATNAV_MODELS"); env != nullptr) {
    std::string list = env;
    std::size_t start = 0;
    while (start <= list.size()) {
      const auto end = std::min(list.find(':', start), list.size());
      if (end > start) folders.push_back(list.substr(start, end - start));
      start = end + 1;
    }
  }
#ifdef DATNAV_MODELS_DIR
  folders.emplace_back(DATNAV_MODELS_DIR);
#endif
  folders.emplace_back("models");
  folders.emplace_back("../models");
  std::string tried;
  for (const auto& folder : folders) {
    const auto path = std::filesystem::path(folder) / (name + ".pt");
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) return path.string();
    tried += (tried.empty() ? "" : ", ") + folder;
  }
  return make_error("", "built-in model '" + name + ".pt' not found (looked in $DATNAV_MODELS, " +
                            "then " + tried + ")");
}

}  // namespace datnav
