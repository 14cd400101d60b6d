#include "datnav/dat/image_encoder.h"

#include "datnav/dat/image_features.h"

namespace datnav::dat {
namespace {

class CellColourEncoder final : public ImageEncoder {
 public:
  CellColourEncoder(int channels, int grid) : channels_(channels), grid_(grid) {}
  std::vector<float> encode(const std::uint8_t* rgb, int width, int height) override {
    return cell_colour_features(rgb, width, height, channels_, grid_);
  }
  int channels() const override { return channels_; }
  int grid() const override { return grid_; }
  std::string spec() const override { return "cell-colour"; }

 private:
  int channels_, grid_;
};

}  // namespace

Expected<std::unique_ptr<ImageEncoder>> make_image_encoder(const std::string& spec, int channels,
                                                           int grid) {
  if (channels <= 0 || grid <= 0) {
    return Error{"image encoder '" + spec + "': the model's image shape " +
                 std::to_string(channels) + " x " + std::to_string(grid) + " x " +
                 std::to_string(grid) + " is not positive"};
  }
  if (spec == "cell-colour") {
    return std::unique_ptr<ImageEncoder>(std::make_unique<CellColourEncoder>(channels, grid));
  }
  return Error{"unknown image encoder '" + spec + "' (known: cell-colour)"};
}

}  // namespace datnav::dat
