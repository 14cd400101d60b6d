// libdatnav_codec.so: image and video encoding and decoding through OpenCV's
// imgcodecs and videoio, loaded at run time by image_codec.cpp (codec_abi.h
// says why). Nothing here throws across the C interface.
#include <algorithm>
#include <cstring>
#include <exception>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "codec_abi.h"

namespace {

cv::Mat wrap(const DatnavCodecImage& image) {
  const int depth = image.bytes_per_sample == 2 ? CV_16U : CV_8U;
  return cv::Mat(image.height, image.width, CV_MAKETYPE(depth, image.channels),
                 const_cast<void*>(image.data), image.stride);
}

void copy_message(const char* what, char* error, std::size_t error_size) {
  if (!error || error_size == 0) return;
  const std::size_t n = std::min(std::strlen(what), error_size - 1);
  std::memcpy(error, what, n);
  error[n] = '\0';
}

int decode_rgba(const void* data, std::size_t size, int* width, int* height, DatnavCodecStore store,
                void* context) {
  try {
    const cv::Mat raw(1, static_cast<int>(size), CV_8UC1, const_cast<void*>(data));
    cv::Mat image = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
    if (image.empty()) return 0;
    if (image.depth() != CV_8U) image.convertTo(image, CV_8U, 1.0 / 256.0);
    cv::Mat rgba;
    switch (image.channels()) {
      case 1:
        cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
        break;
      case 3:
        cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
        break;
      case 4:
        cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
        break;
      default:
        return 0;
    }
    *width = rgba.cols;
    *height = rgba.rows;
    store(context, rgba.datastart, static_cast<std::size_t>(rgba.dataend - rgba.datastart));
    return 1;
  } catch (...) {  // a cv::Exception on a malformed file, or bad_alloc
    return 0;
  }
}

int encode(const DatnavCodecImage* image, const char* extension, DatnavCodecStore store,
           void* context, char* error, std::size_t error_size) {
  try {
    std::vector<unsigned char> bytes;
    if (!cv::imencode(extension, wrap(*image), bytes)) return 0;
    store(context, bytes.data(), bytes.size());
    return 1;
  } catch (const std::exception& e) {
    copy_message(e.what(), error, error_size);
    return -1;
  } catch (...) {
    copy_message("unknown exception", error, error_size);
    return -1;
  }
}

void* video_open(const char* path, const char* fourcc, double fps, int width, int height) {
  try {
    auto writer = std::make_unique<cv::VideoWriter>();
    if (!writer->open(path, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]),
                      fps, cv::Size(width, height), true))
      return nullptr;
    return writer.release();
  } catch (...) {
    return nullptr;
  }
}

void video_write(void* writer, const DatnavCodecImage* bgr) {
  try {
    static_cast<cv::VideoWriter*>(writer)->write(wrap(*bgr));
  } catch (...) {  // the caller checks the finished file's size
  }
}

void video_close(void* writer) {
  auto* w = static_cast<cv::VideoWriter*>(writer);
  try {
    w->release();
  } catch (...) {
  }
  delete w;
}

constexpr DatnavCodecApi kApi{
    datnav::kDatnavCodecAbiVersion, decode_rgba, encode, video_open, video_write, video_close};

}  // namespace

extern "C" __attribute__((visibility("default"))) const DatnavCodecApi* datnav_codec_api() {
  return &kApi;
}
