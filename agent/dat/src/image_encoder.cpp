#include "datnav/dat/image_encoder.h"

#include <torch/script.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "blas.h"
#include "cnn_encoder.h"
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

std::string shape_text(int channels, int grid) {
  return std::to_string(channels) + " x " + std::to_string(grid) + " x " + std::to_string(grid);
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

// The documented input of a "torchscript:" encoder (image_encoder.h).
torch::Tensor torchscript_input(const std::uint8_t* rgb, int width, int height) {
  constexpr int S = kTorchScriptEncoderSize;
  torch::Tensor image;
  if (rgb == nullptr || width <= 0 || height <= 0) {
    image = torch::zeros({1, 3, S, S});
  } else {
    const auto bytes = torch::from_blob(const_cast<std::uint8_t*>(rgb), {height, width, 3},
                                        torch::kUInt8);  // read only: converted at once below
    image = bytes.permute({2, 0, 1}).to(torch::kFloat32).div(255.0f).unsqueeze(0).contiguous();
    image = at::upsample_bilinear2d(image, {S, S}, false);
  }
  const auto mean = torch::tensor({0.485f, 0.456f, 0.406f}).view({1, 3, 1, 1});
  const auto std = torch::tensor({0.229f, 0.224f, 0.225f}).view({1, 3, 1, 1});
  return image.sub(mean).div(std).contiguous();
}

class TorchScriptEncoder final : public ImageEncoder {
 public:
  TorchScriptEncoder(torch::jit::Module module, std::string spec, int channels, int grid)
      : module_(std::move(module)), spec_(std::move(spec)), channels_(channels), grid_(grid) {}

  std::vector<float> encode(const std::uint8_t* rgb, int width, int height) override {
    std::vector<float> out(static_cast<std::size_t>(channels_) * grid_ * grid_, 0.0f);
    if (rgb == nullptr || width <= 0 || height <= 0) return out;
    try {
      const auto blas_lock = lock_blas_if_unsafe();
      torch::NoGradGuard no_grad;
      const auto y = module_.forward({torchscript_input(rgb, width, height)})
                         .toTensor()
                         .to(torch::kFloat32)
                         .contiguous();
      if (static_cast<std::size_t>(y.numel()) == out.size()) {
        std::memcpy(out.data(), y.data_ptr<float>(), out.size() * sizeof(float));
      } else {
        report("its output has " + std::to_string(y.numel()) + " values instead of " +
               std::to_string(out.size()));
      }
    } catch (const std::exception& e) {  // never throw inside the step loop
      report(first_line(e.what()));
    }
    return out;
  }
  int channels() const override { return channels_; }
  int grid() const override { return grid_; }
  std::string spec() const override { return spec_; }

 private:
  void report(const std::string& problem) {
    if (reported_.exchange(true)) return;  // once; encode() may run on several threads
    std::cerr << "datnav: image encoder '" << spec_
              << "' failed (features set to zero): " << problem << "\n";
  }
  torch::jit::Module module_;
  std::string spec_;
  int channels_, grid_;
  std::atomic<bool> reported_{false};
};

Expected<std::unique_ptr<ImageEncoder>> make_torchscript_encoder(const std::string& file,
                                                                 const std::string& spec,
                                                                 int channels, int grid) {
  if (!std::filesystem::is_regular_file(file)) {
    return make_error(file, "TorchScript image encoder file not found");
  }
  torch::jit::Module module;
  try {
    module = torch::jit::load(file, torch::kCPU);
  } catch (const std::exception& e) {
    return make_error(file,
                      "not a TorchScript module (torch.jit.save output): " + first_line(e.what()));
  }
  module.eval();
  torch::Tensor y;
  const std::string input = "[1, 3, " + std::to_string(kTorchScriptEncoderSize) + ", " +
                            std::to_string(kTorchScriptEncoderSize) + "]";
  try {
    torch::NoGradGuard no_grad;
    const auto result = module.forward({torchscript_input(nullptr, 0, 0)});
    if (!result.isTensor()) {
      return make_error(file, "TorchScript image encoder's forward does not return a tensor");
    }
    y = result.toTensor();
  } catch (const std::exception& e) {
    return make_error(file, "TorchScript image encoder's forward fails on a " + input +
                                " input: " + first_line(e.what()));
  }
  auto sizes = y.sizes().vec();
  if (sizes.size() == 4 && sizes[0] == 1) sizes.erase(sizes.begin());
  if (sizes.size() != 3 || sizes[0] != channels || sizes[1] != grid || sizes[2] != grid) {
    std::ostringstream got;
    got << y.sizes();
    return make_error(file, "TorchScript image encoder gives " + got.str() + " for a " + input +
                                " input but the model expects [1, " + std::to_string(channels) +
                                ", " + std::to_string(grid) + ", " + std::to_string(grid) + "] (" +
                                shape_text(channels, grid) + ")");
  }
  return std::unique_ptr<ImageEncoder>(
      std::make_unique<TorchScriptEncoder>(std::move(module), spec, channels, grid));
}

}  // namespace

Expected<std::unique_ptr<ImageEncoder>> make_image_encoder(const std::string& spec, int channels,
                                                           int grid) {
  if (channels <= 0 || grid <= 0) {
    return Error{"image encoder '" + spec + "': the model's image shape " +
                 shape_text(channels, grid) + " is not positive"};
  }
  if (spec == "cell-colour") {
    return std::unique_ptr<ImageEncoder>(std::make_unique<CellColourEncoder>(channels, grid));
  }
  const auto colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? spec : spec.substr(0, colon);
  const std::string argument = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (colon != std::string::npos && argument.empty()) {
    return Error{"image encoder '" + spec + "': no file or name after '" + kind + ":'"};
  }
  if (kind == "cnn" && colon != std::string::npos) {
    return make_cnn_encoder(argument, spec, channels, grid);
  }
  if (kind == "builtin" && colon != std::string::npos) {
    auto file = find_model_file(argument);
    if (!file) return Error{"image encoder '" + spec + "': " + file.error().message};
    return make_cnn_encoder(*file, spec, channels, grid);
  }
  if (kind == "torchscript" && colon != std::string::npos) {
    return make_torchscript_encoder(argument, spec, channels, grid);
  }
  return Error{"unknown image encoder '" + spec +
               "' (known: cell-colour, cnn:FILE, builtin:NAME, torchscript:FILE)"};
}

}  // namespace datnav::dat
