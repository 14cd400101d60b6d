// Checked file writes shared by every writer (results, episodes, scenes,
// caches, exports, tables, pictures).
//
// Every write and every close is checked; a failure becomes an Error naming
// the file and the reason ("No space left on device (disk full)"). Whole
// files are written to a temporary sibling and renamed over the target only
// when complete, so an interrupted or failed write never leaves a torn file
// that a later run would trust.
#pragma once

#include <string>
#include <string_view>

#include "datnav/base/expected.h"

namespace datnav {

// strerror(err), with "(disk full)" after ENOSPC, EFBIG and EDQUOT.
std::string describe_errno(int err);

// The temporary sibling that write_file_atomic() writes first:
// "<path>.tmp.<pid>" (two processes never share one).
std::string temporary_path(const std::string& path);

// Writes `bytes` to temporary_path(path), flushes it to the disk, renames it
// over `path`. On any failure the temporary file is removed, `path` is left
// as it was, and the Error names `path`.
Expected<bool> write_file_atomic(const std::string& path, std::string_view bytes);

// Renames a finished temporary file over `path` (fsyncs first), or removes it
// and reports why.
Expected<bool> commit_temporary(const std::string& temporary, const std::string& path);

// An append-only file written with checked write(2) calls: the results file
// of `datnav eval`. Holds an exclusive advisory lock (flock) for its
// lifetime, so a second process on the same file is refused.
class AppendFile {
 public:
  // Opens (creating) `path` for appending and locks it; fails naming the
  // file when it cannot be opened or another process holds the lock.
  static Expected<AppendFile> open(const std::string& path);
  AppendFile() = default;
  AppendFile(AppendFile&& o) noexcept;
  AppendFile& operator=(AppendFile&& o) noexcept;
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  ~AppendFile();

  // Appends all of `bytes` (retrying short writes). On a failed or short
  // write the bytes of this call that did reach the file are cut off again,
  // so the file only ever ends after a complete append.
  Expected<bool> append(std::string_view bytes);
  // fsync + close; reports a failure of either.
  Expected<bool> close();
  const std::string& path() const { return path_; }
  bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
  std::string path_;
};

// Where a shipped model NAME.pt is looked up, first hit wins: every folder of
// the environment variable DATNAV_MODELS (':'-separated), then the source
// tree's models/ (compiled in), then models/ and ../models/ under the working
// directory. Fails naming every folder it tried. ("builtin:NAME" image
// encoders, the shipped detector of --detector learned.)
Expected<std::string> find_model_file(const std::string& name);

}  // namespace datnav
