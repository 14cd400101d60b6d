// Internal (LibTorch): the network of datnav's trained image encoder ("cnn:FILE",
// "builtin:NAME"), its preprocessing and its file format. Shared by the encoder
// (cnn_encoder.cpp) and its training (encoder_training.cpp); see docs/image-encoder.md.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "conv_stack.h"
#include "datnav/base/expected.h"

namespace datnav::dat {

// Sizes of the backbone; stored in the file, so a file describes itself.
struct CnnShape {
  int channels = 32;  // output feature channels
  int grid = 7;       // output is channels x grid x grid
  int size = 96;      // input side, pixels (images are area-resampled to size x size)
  int width = 16;     // channels of the first convolution (then 2x, 4x, 4x)
};

// 5x5/2 -> 3x3/2 -> 3x3/2 -> 3x3/1 convolutions with ReLU, a 1x1 convolution to
// `channels`, ReLU, adaptive average pooling to grid x grid. No batch norm, so
// an image's features never depend on the rest of its batch.
struct CnnBackboneImpl : torch::nn::Module {
  explicit CnnBackboneImpl(const CnnShape& shape);
  // x: [B, 3, size, size] from preprocess_rgb(); returns [B, channels, grid, grid].
  torch::Tensor forward(const torch::Tensor& x);

  CnnShape shape;
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr}, out{nullptr};
};
TORCH_MODULE(CnnBackbone);

// RGB bytes (row-major, width * height * 3) -> [3, size, size] float in [0, 1],
// area-resampled (adaptive average pooling). Null gives zeros.
torch::Tensor resample_rgb(const std::uint8_t* rgb, int width, int height, int size);
// The network's input normalisation: (v - 0.5) / 0.25, any shape.
torch::Tensor normalise_input(const torch::Tensor& resampled);
// normalise_input(resample_rgb(...)).
torch::Tensor preprocess_rgb(const std::uint8_t* rgb, int width, int height, int size);

// One convolution of a network as a layer of a oneDNN graph (conv_stack.h),
// pointing at the module's weights (which must outlive ConvStack::create).
ConvLayerSpec conv_layer(const char* name, int input, const torch::nn::Conv2d& conv, bool relu);
// Whether every parameter of `net` is a contiguous float tensor (as conv_layer needs).
bool contiguous_float_parameters(const torch::nn::Module& net);

// File format (a torch::serialize archive): "datnav_cnn_encoder_format" (int64
// tensor, 1), "datnav_cnn_encoder_shape" (text "channels=..\ngrid=..\nsize=..\nwidth=.."),
// "datnav_cnn_encoder_info" (free text: how it was trained), "weights" (flat
// parameter names -> tensors).
Expected<bool> save_cnn(const CnnBackbone& net, const std::string& info, const std::string& path);
struct LoadedCnn {
  CnnBackbone net{nullptr};
  std::string info;
};
// Refuses a missing/corrupt file, another format, a bad shape record and a
// missing or mis-shaped parameter, naming the file.
Expected<LoadedCnn> load_cnn(const std::string& path);

}  // namespace datnav::dat
