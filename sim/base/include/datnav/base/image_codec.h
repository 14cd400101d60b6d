// Image and video encoding and decoding (PNG, JPEG, ... and MP4) through
// datnav's codec module, libdatnav_codec.so.
//
// The module alone links OpenCV's imgcodecs and videoio, whose 230 or so
// shared libraries (GDAL, FFmpeg, ...) take 300 ms to load; it is loaded the
// first time one of these functions runs, once per process, so that commands
// that read or write no picture do not pay for it. It is found as
// datnav-mesh-check is: $DATNAV_CODEC if set, else beside the executable or
// shared object, else the build tree's, else the installed one (lib/datnav/).
// When it cannot be found or loaded, every function returns one Error that
// names what is missing and how to fix it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav {

// Loads the module if that has not been tried yet; the Error (the same one
// every later call gets) says what is missing and how to fix it.
Expected<bool> load_image_codec();

// A decoded image: 8-bit RGBA, rows top to bottom.
struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes
};

// Decodes an image file's bytes (PNG, JPEG, BMP, ...: what OpenCV's
// cv::imdecode reads; grey, 16-bit and alpha images are converted) into
// `out`: true, or false when they are not an image it reads; an Error when
// the module is missing.
Expected<bool> decode_image_rgba(const void* data, std::size_t size, RgbaImage& out);

// An image in memory as OpenCV lays it out: `height` rows `stride` bytes
// apart, each of `width` pixels of `channels` samples (1 grey, 3 BGR, 4 BGRA)
// of `bytes_per_sample` bytes (1, or 2 for 16-bit PNG). Not owned.
struct ImageView {
  const void* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 3;
  int bytes_per_sample = 1;
  std::size_t stride = 0;
};

// The view of a cv::Mat (a template so that this header needs no OpenCV).
template <class Mat>
ImageView image_view(const Mat& image) {
  return {image.data,   image.cols, image.rows, image.channels(), int(image.elemSize1()),
          image.step[0]};
}

// Encodes `image` to the format `extension` names (".png", ".jpg", ...), as
// cv::imencode does, into `bytes`: true, or false when OpenCV declined; an
// Error with OpenCV's message when it failed, or when the module is missing.
Expected<bool> encode_image(const ImageView& image, const std::string& extension,
                            std::vector<unsigned char>& bytes);

// A video file written frame by frame (cv::VideoWriter inside the module).
// Move-only; the destructor closes an open file.
class VideoWriter {
 public:
  VideoWriter() = default;
  VideoWriter(VideoWriter&& other) noexcept;
  VideoWriter& operator=(VideoWriter&& other) noexcept;
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  ~VideoWriter();

  // Opens `path` (its extension picks the container: ".mp4") for `fps` frames
  // a second of width x height pixels, encoded with the four-character code
  // `fourcc` ("avc1" for H.264, "mp4v" for MPEG-4 part 2, ...): true, or false
  // when OpenCV has no such encoder or cannot write there; an Error when the
  // module is missing. A file already open is closed first.
  Expected<bool> open(const std::string& path, std::string_view fourcc, double fps, int width,
                      int height);
  bool is_open() const { return writer_ != nullptr; }
  // Appends one frame of 8-bit BGR pixels, the size given to open().
  void write(const ImageView& bgr);
  // Finishes the file; nothing when none is open.
  void release();

 private:
  void* writer_ = nullptr;  // the module's cv::VideoWriter
};

}  // namespace datnav
