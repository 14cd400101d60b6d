// Internal to datnav_dat: inference of a fixed graph of 2-D convolutions (each
// with its bias and an optional ReLU) on one image at a time through oneDNN,
// with the weights reordered once into oneDNN's blocked layouts, the ReLU fused
// into its convolution, the activations kept blocked between layers and, for
// 3x3 stride-1 convolutions, oneDNN's Winograd algorithm where the CPU has it.
// The learned detector and the trained image encoder run their frames through
// it (docs/detector.md, "Inference"); LibTorch's forward stays the reference,
// the training path and the fallback. No LibTorch types here.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace datnav::dat {

struct ConvLayerSpec {
  std::string name;  // for implementations() and error messages
  int input = -1;    // -1: the image; otherwise the index of an earlier layer
  int in_channels = 0, out_channels = 0;
  int kernel = 1, stride = 1, padding = 0, dilation = 1;  // square, pixels
  bool relu = false;                                      // max(0, x) after the bias
  const float* weight = nullptr;  // [out][in][kernel][kernel], read at creation only
  const float* bias = nullptr;    // [out], read at creation only
};

enum class ConvAlgorithm {
  kDirect,    // oneDNN's direct convolutions everywhere
  kWinograd,  // Winograd F(4x4, 3x3) for 3x3 stride-1 undilated layers where oneDNN has it
};

class ConvStack {
 public:
  ~ConvStack();
  ConvStack(const ConvStack&) = delete;
  ConvStack& operator=(const ConvStack&) = delete;

  // The graph `layers` (in order: a layer reads the image or an earlier layer)
  // on a [channels, size, size] image; `outputs` are the layers whose results
  // run() makes readable. Null, with the reason in *why, when datnav was built
  // without oneDNN (libdnnl-dev) or oneDNN refuses a layer.
  static std::unique_ptr<ConvStack> create(const std::vector<ConvLayerSpec>& layers, int channels,
                                           int size, const std::vector<int>& outputs,
                                           ConvAlgorithm algorithm, std::string* why);

  // image: [channels][size][size] floats (read during the call only). Not for
  // two threads at once on one stack; separate stacks run in parallel.
  void run(const float* image);
  // Output k (the k-th of `outputs`): [channels][side][side] floats of the
  // last run(), valid until the next one.
  const float* output(int k) const;
  int output_channels(int k) const;
  int output_side(int k) const;
  // oneDNN's implementation of each layer, e.g. "conv1 jit:avx512_core, ...".
  std::string implementations() const;

 private:
  struct Impl;
  explicit ConvStack(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Which path the detector and the encoder take, from DATNAV_CONV: "torch"
// (LibTorch's forward), "direct" (oneDNN, no Winograd) or unset / "winograd"
// (the default). Another value is refused with a message naming the variable.
enum class ConvBackend { kTorch, kDirect, kWinograd };
struct ConvBackendChoice {
  ConvBackend backend = ConvBackend::kWinograd;
  std::string error;  // non-empty: DATNAV_CONV holds something else
};
ConvBackendChoice conv_backend_from_env();

// Says once per process and `what` on stderr that `what` runs on LibTorch's
// convolutions because the oneDNN graph was refused (`why`).
void warn_torch_fallback(const std::string& what, const std::string& why);

// Whether this build has oneDNN (libdnnl-dev found at configure time).
bool conv_stack_available();

}  // namespace datnav::dat
