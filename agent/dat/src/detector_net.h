// Internal (LibTorch): the network of datnav's learned detector, its file format
// and its decoding (learned_detector.h describes the model).
#pragma once

#include <torch/torch.h>

#include <string>

#include "conv_stack.h"
#include "datnav/base/expected.h"
#include "datnav/render/detector.h"

namespace datnav::dat {

struct DetectorShape {
  int categories = 22;  // rows (the target set's size)
  int size = 128;       // input side, pixels
  int width = 16;       // first convolution's channels
  int embed = 16;       // appearance channels
  int cells() const { return size / 8; }
};

struct DetectorNetImpl : torch::nn::Module {
  explicit DetectorNetImpl(const DetectorShape& shape);
  struct Output {
    torch::Tensor heat;   // [B, C, G, G] logits
    torch::Tensor box;    // [B, 4, G, G] log of the distances (fractions of the image side)
    torch::Tensor embed;  // [B, E, G, G] relu'd embedding
  };
  // x: [B, 3, size, size] normalised (normalise_input of cnn_encoder_net.h).
  Output forward(const torch::Tensor& x);

  DetectorShape shape;
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr}, conv5{nullptr},
      embedding{nullptr}, heatmap{nullptr}, boxes{nullptr};
};
TORCH_MODULE(DetectorNet);

// The rows of one image from the network's output for it (batch index b):
// confidences, boxes scaled to a width x height frame, and the appearance.
void decode_rows(const DetectorNetImpl::Output& out, int b, int width, int height,
                 float min_confidence, Detections& rows, std::vector<float>& appearance);

struct DetectorFile {
  DetectorNet net{nullptr};
  std::string target_set;
  float min_confidence = 0.05f;
  std::string info;
};
// torch::serialize archive: "datnav_detector_format" (1), "datnav_detector_header"
// (text key=value: target_set, categories, size, width, embed, min_confidence),
// "datnav_detector_info" (free text), "weights/NAME" tensors.
Expected<bool> save_detector(const DetectorFile& file, const std::string& path);
Expected<DetectorFile> load_detector(const std::string& path);

// The network as a oneDNN graph (conv_stack.h) for one [3, size, size] image:
// conv1-5, the embedding and the box head on conv5, the heat map on the
// embedding; outputs 0, 1, 2 are heat, box and embed of forward(). Null where
// oneDNN is not there or refuses, with the reason in *why.
std::unique_ptr<ConvStack> detector_stack(DetectorNetImpl& net, ConvAlgorithm algorithm,
                                          std::string* why);

// make_learned_detector (learned_detector.h) on a given convolution path, not
// DATNAV_CONV's: kTorch runs LibTorch's forward, the others the oneDNN graph
// (falling back to LibTorch, with one warning on stderr, where it is refused).
Expected<std::unique_ptr<PixelDetector>> make_learned_detector_on(const std::string& file,
                                                                  const TargetSet& targets,
                                                                  ConvBackend backend);

}  // namespace datnav::dat
