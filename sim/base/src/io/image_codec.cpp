#include "datnav/base/image_codec.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cassert>
#include <cstdlib>
#include <filesystem>
#include <mutex>

#include "codec_abi.h"
#include "datnav/base/helper_files.h"

namespace datnav {
namespace {

constexpr const char* kModuleName = DATNAV_CODEC_FILE_NAME;  // libdatnav_codec.so
constexpr const char* kEnvVar = "DATNAV_CODEC";

struct LoadedCodec {
  const DatnavCodecApi* api = nullptr;
  std::string error;  // why api is null
};

LoadedCodec load_module() {
  const detail::HelperFile helper{kModuleName, kEnvVar, DATNAV_CODEC_BUILD_PATH,
                                  DATNAV_CODEC_INSTALL_PATH, R_OK};
  const std::string what = std::string("datnav's image and video codec module ") + kModuleName;
  const std::string path = detail::find_helper_file(helper);
  if (path.empty()) {
    return {nullptr, what +
                         " was not found beside the program, at " DATNAV_CODEC_BUILD_PATH
                         " or at " DATNAV_CODEC_INSTALL_PATH
                         " (build or install datnav's datnav_codec target, or set " +
                         std::string(kEnvVar) + " to its path)"};
  }
  const char* set = std::getenv(kEnvVar);
  const bool from_env = set && *set;
  std::error_code ec;
  if (from_env && !std::filesystem::is_regular_file(path, ec)) {
    return {nullptr, what + " is not at " + path + ", where " + kEnvVar + " points (set " +
                         kEnvVar + " to its path, or unset it)"};
  }
  const std::string fix =
      from_env ? std::string(" (set ") + kEnvVar + " to the path of " + kModuleName + ")"
               : std::string(" (rebuild or reinstall datnav, or set ") + kEnvVar +
                     " to the path of a working " + kModuleName + ")";
  void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) {
    const char* why = dlerror();
    return {nullptr, what + " at " + path + " cannot be loaded: " + (why ? why : "dlopen failed") +
                         "; it needs OpenCV's libopencv-imgcodecs and libopencv-videoio "
                         "(tools/install-deps.sh)" +
                         fix};
  }
  using Entry = const DatnavCodecApi* (*)();
  const auto entry = reinterpret_cast<Entry>(dlsym(library, kDatnavCodecEntryPoint));
  const DatnavCodecApi* api = entry ? entry() : nullptr;
  const int version = api ? api->abi_version : 0;
  if (!api || version != kDatnavCodecAbiVersion) dlclose(library);
  if (!api) {
    return {nullptr,
            path + " is not " + what + " (it has no " + kDatnavCodecEntryPoint + ")" + fix};
  }
  if (version != kDatnavCodecAbiVersion) {
    return {nullptr, what + " at " + path + " was built for another datnav (codec interface " +
                         std::to_string(version) + ", this program needs " +
                         std::to_string(kDatnavCodecAbiVersion) + ")" + fix};
  }
  // Never closed: the module stays for the life of the process.
  return {api, {}};
}

const LoadedCodec& codec() {
  static std::once_flag once;
  static LoadedCodec loaded;
  std::call_once(once, [] { loaded = load_module(); });
  return loaded;
}

// Appends what the module hands over to a std::vector (of any byte type).
template <class Bytes>
void append_to(void* context, const unsigned char* bytes, std::size_t size) {
  auto& out = *static_cast<Bytes*>(context);
  out.insert(out.end(), bytes, bytes + size);
}

DatnavCodecImage to_codec(const ImageView& image) {
  return {image.data,  image.width, image.height, image.channels, image.bytes_per_sample,
          image.stride};
}

}  // namespace

Expected<bool> load_image_codec() {
  const LoadedCodec& loaded = codec();
  if (!loaded.api) return Error{loaded.error};
  return true;
}

Expected<bool> decode_image_rgba(const void* data, std::size_t size, RgbaImage& out) {
  const LoadedCodec& loaded = codec();
  if (!loaded.api) return Error{loaded.error};
  out = RgbaImage{};
  if (size == 0) return false;
  const int decoded = loaded.api->decode_rgba(data, size, &out.width, &out.height,
                                              append_to<std::vector<std::uint8_t>>, &out.rgba);
  if (!decoded) out = RgbaImage{};
  return decoded != 0;
}

Expected<bool> encode_image(const ImageView& image, const std::string& extension,
                            std::vector<unsigned char>& bytes) {
  const LoadedCodec& loaded = codec();
  if (!loaded.api) return Error{loaded.error};
  bytes.clear();
  const DatnavCodecImage view = to_codec(image);
  char message[512] = "";
  const int encoded =
      loaded.api->encode(&view, extension.c_str(), append_to<std::vector<unsigned char>>, &bytes,
                         message, sizeof message);
  if (encoded < 0) return Error{message};
  return encoded == 1;
}

VideoWriter::VideoWriter(VideoWriter&& other) noexcept : writer_(other.writer_) {
  other.writer_ = nullptr;
}

VideoWriter& VideoWriter::operator=(VideoWriter&& other) noexcept {
  if (this != &other) {
    release();
    writer_ = other.writer_;
    other.writer_ = nullptr;
  }
  return *this;
}

VideoWriter::~VideoWriter() { release(); }

Expected<bool> VideoWriter::open(const std::string& path, std::string_view fourcc, double fps,
                                 int width, int height) {
  assert(fourcc.size() == 4);
  release();
  const LoadedCodec& loaded = codec();
  if (!loaded.api) return Error{loaded.error};
  const std::string code(fourcc);
  writer_ = loaded.api->video_open(path.c_str(), code.c_str(), fps, width, height);
  return writer_ != nullptr;
}

void VideoWriter::write(const ImageView& bgr) {
  assert(writer_);
  const DatnavCodecImage view = to_codec(bgr);
  codec().api->video_write(writer_, &view);
}

void VideoWriter::release() {
  if (!writer_) return;
  codec().api->video_close(writer_);
  writer_ = nullptr;
}

}  // namespace datnav
