// Image encoders: RGB -> the image feature map a DatModel reads
// (channels x grid x grid floats, channel-major). Torch-free façade; see
// docs/image-encoder.md.
//
// Specs (DatConfig::image_encoder, `--image-encoder`):
//   "cell-colour"       the training-free colour-statistics encoder (image_features.h)
//   "cnn:FILE"          a CNN trained by `datnav train-encoder` (encoder_training.h):
//                       the image is area-resampled to the file's input size (96 x 96
//                       for the shipped one), 4 convolutions, a 1x1 convolution to
//                       `channels`, ReLU, average pooling to grid x grid
//   "builtin:NAME"      "cnn:" of NAME.pt found by find_model_file() (e.g.
//                       builtin:encoder-cpu, the cpu preset's default)
//   "torchscript:FILE"  any TorchScript module a user brings (e.g. a torchvision
//                       ResNet18 without its pooling and fc layers). Contract:
//                       forward(x) with x a float tensor [1, 3, 224, 224]: the RGB
//                       image with values in [0, 1] resized to 224 x 224
//                       (torch.nn.functional.interpolate, bilinear,
//                       align_corners=False, no antialias) and normalised per
//                       channel with the ImageNet mean (0.485, 0.456, 0.406) and
//                       std (0.229, 0.224, 0.225); it returns a float tensor
//                       [1, channels, grid, grid] (or [channels, grid, grid]).
//                       The shape is checked once at load time on a black image.
// Relative FILEs are relative to the working directory.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/base/file_io.h"

namespace datnav::dat {

class ImageEncoder {
 public:
  virtual ~ImageEncoder() = default;
  // `rgb`: width * height * 3 bytes, row-major; null (no image) gives all zeros.
  // Returns channels() * grid() * grid() values.
  virtual std::vector<float> encode(const std::uint8_t* rgb, int width, int height) = 0;
  // The same for several images of one size at once (null entries give zeros);
  // encoders with a network run one batched forward (equal to encode() up to
  // float rounding). The default calls encode() for each.
  virtual std::vector<std::vector<float>> encode_batch(const std::vector<const std::uint8_t*>& rgb,
                                                       int width, int height) {
    std::vector<std::vector<float>> out;
    out.reserve(rgb.size());
    for (const auto* image : rgb) out.push_back(encode(image, width, height));
    return out;
  }
  virtual int channels() const = 0;
  virtual int grid() const = 0;
  // The spec this encoder was made from (recorded in checkpoints).
  virtual std::string spec() const = 0;
};

// Makes the encoder `spec` for a model expecting `channels` x `grid` x `grid`
// features; a spec whose output does not have that shape is refused with a
// message naming both shapes, an unknown spec or unreadable file by name.
Expected<std::unique_ptr<ImageEncoder>> make_image_encoder(const std::string& spec, int channels,
                                                           int grid);

// Whether `spec` has the form of a spec above (cell-colour, or cnn: / builtin: /
// torchscript: with a non-empty argument); files are not opened.
bool is_image_encoder_spec(const std::string& spec);

// Side of the square image a "torchscript:" encoder receives, pixels.
inline constexpr int kTorchScriptEncoderSize = 224;

// "builtin:NAME" is NAME.pt found by find_model_file() (datnav/base/file_io.h).
using datnav::find_model_file;

}  // namespace datnav::dat
