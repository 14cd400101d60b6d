// Image encoders: RGB -> the image feature map a DatModel reads
// (channels x grid x grid floats, channel-major). Torch-free façade.
//
// Specs (DatConfig::image_encoder, `--image-encoder`):
//   "cell-colour"      the training-free colour-statistics encoder (image_features.h)
// Later specs (trained and TorchScript encoders) are added by make_image_encoder.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datnav/sim/expected.h"

namespace datnav::dat {

class ImageEncoder {
 public:
  virtual ~ImageEncoder() = default;
  // `rgb`: width * height * 3 bytes, row-major; null (no image) gives all zeros.
  // Returns channels() * grid() * grid() values.
  virtual std::vector<float> encode(const std::uint8_t* rgb, int width, int height) = 0;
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

}  // namespace datnav::dat
