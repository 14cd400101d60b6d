// The C interface of datnav's codec module (libdatnav_codec.so,
// codec_module.cpp), which alone links OpenCV's imgcodecs and videoio: those
// pull in about 230 shared libraries (GDAL, FFmpeg, ...) whose loading cost
// every datnav command 300 ms at start-up. image_codec.cpp opens the module
// with dlopen the first time an image or a video is encoded or decoded.
//
// Plain C types only: the module and the program may be built apart, and no
// C++ exception or object crosses the boundary. Bump kDatnavCodecAbiVersion
// on any change to this file.
#pragma once

#include <cstddef>

extern "C" {

// Receives bytes the module produced (an encoded file, decoded pixels); they
// are valid only during the call.
using DatnavCodecStore = void (*)(void* context, const unsigned char* bytes, std::size_t size);

// An image as OpenCV lays it out: `height` rows `stride` bytes apart, each of
// `width` pixels of `channels` samples (1 grey, 3 BGR, 4 BGRA) of
// `bytes_per_sample` bytes (1, or 2 for 16-bit samples).
struct DatnavCodecImage {
  const void* data;
  int width;
  int height;
  int channels;
  int bytes_per_sample;
  std::size_t stride;
};

struct DatnavCodecApi {
  int abi_version;  // kDatnavCodecAbiVersion of the module's build
  // Decodes an image file's bytes (whatever cv::imdecode reads) to 8-bit
  // RGBA, rows top to bottom: 1 and `store` called once with width * height
  // * 4 bytes, or 0 when they are not an image it reads.
  int (*decode_rgba)(const void* data, std::size_t size, int* width, int* height,
                     DatnavCodecStore store, void* context);
  // Encodes `image` to the format `extension` names (".png", ".jpg", ...), as
  // cv::imencode: 1 and `store` called once with the file's bytes, 0 when
  // OpenCV declined, -1 when it failed with a message (written to `error`,
  // `error_size` bytes at most, NUL-terminated).
  int (*encode)(const DatnavCodecImage* image, const char* extension, DatnavCodecStore store,
                void* context, char* error, std::size_t error_size);
  // A cv::VideoWriter for `path` with the four-character code `fourcc`
  // ("avc1", "mp4v", ...), `fps` frames a second of width x height BGR
  // pixels; NULL when it cannot be opened with that codec.
  void* (*video_open)(const char* path, const char* fourcc, double fps, int width, int height);
  // Appends one frame (8-bit BGR, the size given to video_open).
  void (*video_write)(void* writer, const DatnavCodecImage* bgr);
  // Finishes the file and frees the writer.
  void (*video_close)(void* writer);
};

// The module's one exported symbol.
const DatnavCodecApi* datnav_codec_api();
}

namespace datnav {
inline constexpr int kDatnavCodecAbiVersion = 1;
inline constexpr const char* kDatnavCodecEntryPoint = "datnav_codec_api";
}  // namespace datnav
