#include "zip_io.h"

#include <minizip/unzip.h>

#include <algorithm>
#include <cctype>
#include <cstring>

namespace datnav::detail {

std::string normalise_zip_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string current;
  auto flush = [&] {
    if (current == "..") {
      if (!parts.empty()) parts.pop_back();
    } else if (!current.empty() && current != ".") {
      parts.push_back(current);
    }
    current.clear();
  };
  for (char c : path) {
    if (c == '/' || c == '\\') {
      flush();
    } else {
      current += c;
    }
  }
  flush();
  std::string out;
  for (const auto& part : parts) {
    if (!out.empty()) out += '/';
    out += part;
  }
  return out;
}

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}
}  // namespace

ZipIOSystem::ZipIOSystem(const std::string& archive) {
  handle_ = unzOpen64(archive.c_str());
  if (!handle_) return;
  for (int rc = unzGoToFirstFile(handle_); rc == UNZ_OK; rc = unzGoToNextFile(handle_)) {
    char name[1024];
    unz_file_info64 info;
    if (unzGetCurrentFileInfo64(handle_, &info, name, sizeof name, nullptr, 0, nullptr, 0) ==
        UNZ_OK) {
      names_[lower(normalise_zip_path(name))] = name;
    }
  }
}

ZipIOSystem::~ZipIOSystem() {
  if (handle_) unzClose(handle_);
}

bool ZipIOSystem::Exists(const char* file) const {
  return names_.count(lower(normalise_zip_path(file))) > 0;
}

bool ZipIOSystem::read(const std::string& file, std::vector<char>& out) const {
  const auto it = names_.find(lower(normalise_zip_path(file)));
  if (it == names_.end()) return false;
  if (unzLocateFile(handle_, it->second.c_str(), 1) != UNZ_OK) return false;
  unz_file_info64 info;
  if (unzGetCurrentFileInfo64(handle_, &info, nullptr, 0, nullptr, 0, nullptr, 0) != UNZ_OK) {
    return false;
  }
  if (unzOpenCurrentFile(handle_) != UNZ_OK) return false;
  out.resize(info.uncompressed_size);
  std::size_t done = 0;
  while (done < out.size()) {
    const int n = unzReadCurrentFile(
        handle_, out.data() + done,
        static_cast<unsigned>(std::min<std::size_t>(out.size() - done, 1 << 20)));
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  unzCloseCurrentFile(handle_);
  return done == out.size();
}

Assimp::IOStream* ZipIOSystem::Open(const char* file, const char* mode) {
  if (std::strchr(mode, 'w')) return nullptr;
  std::vector<char> bytes;
  if (!read(file, bytes)) return nullptr;
  return new MemoryStream(std::move(bytes));
}

void ZipIOSystem::Close(Assimp::IOStream* stream) { delete stream; }

size_t MemoryStream::Read(void* buffer, size_t size, size_t count) {
  if (size == 0) return 0;
  const size_t available = (bytes_.size() - position_) / size;
  const size_t n = std::min(count, available);
  std::memcpy(buffer, bytes_.data() + position_, n * size);
  position_ += n * size;
  return n;
}

aiReturn MemoryStream::Seek(size_t offset, aiOrigin origin) {
  size_t target = offset;
  if (origin == aiOrigin_CUR) target = position_ + offset;
  if (origin == aiOrigin_END) target = bytes_.size() - offset;
  if (target > bytes_.size()) return aiReturn_FAILURE;
  position_ = target;
  return aiReturn_SUCCESS;
}

}  // namespace datnav::detail
