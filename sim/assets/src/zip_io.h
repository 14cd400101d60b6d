// Private: an assimp IOSystem that reads files from inside a zip archive
// (Sweet Home 3D .sh3f), so OBJ + MTL + textures load straight from the package.
#pragma once

#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <map>
#include <string>
#include <vector>

namespace datnav::detail {

// Normalises "a/./b/../c", "\\" and a leading "/" into "a/c".
std::string normalise_zip_path(const std::string& path);

class ZipIOSystem : public Assimp::IOSystem {
 public:
  explicit ZipIOSystem(const std::string& archive);
  ~ZipIOSystem() override;
  ZipIOSystem(const ZipIOSystem&) = delete;
  ZipIOSystem& operator=(const ZipIOSystem&) = delete;

  bool is_open() const { return handle_ != nullptr; }
  bool Exists(const char* file) const override;
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* file, const char* mode = "rb") override;
  void Close(Assimp::IOStream* stream) override;
  // Whole entry, or false when absent.
  bool read(const std::string& file, std::vector<char>& out) const;

 private:
  void* handle_ = nullptr;                    // unzFile
  std::map<std::string, std::string> names_;  // lower-case normalised -> stored name
};

// An IOStream over bytes held in memory.
class MemoryStream : public Assimp::IOStream {
 public:
  explicit MemoryStream(std::vector<char> bytes) : bytes_(std::move(bytes)) {}
  size_t Read(void* buffer, size_t size, size_t count) override;
  size_t Write(const void*, size_t, size_t) override { return 0; }
  aiReturn Seek(size_t offset, aiOrigin origin) override;
  size_t Tell() const override { return position_; }
  size_t FileSize() const override { return bytes_.size(); }
  void Flush() override {}

 private:
  std::vector<char> bytes_;
  size_t position_ = 0;
};

}  // namespace datnav::detail
