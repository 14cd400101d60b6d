// The learned detector's and the image encoder's time per frame on each
// convolution path (conv_stack.h): LibTorch's forward, oneDNN direct and
// oneDNN with Winograd, and the area resampling they start with. One thread,
// the shipped models (models/detector-cpu.pt, models/encoder-cpu.pt), a
// 300 x 300 frame as the cache renders: build/tests/bench_perception. Not run
// by ctest (docs/detector.md, "Inference").
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <random>

#include "cnn_encoder.h"
#include "cnn_encoder_net.h"
#include "datnav/base/categories.h"
#include "datnav/base/heap.h"
#include "detector_net.h"

namespace {

using namespace datnav;
using namespace datnav::dat;

const bool kSetUp = [] {
  keep_freed_memory();  // as the datnav CLI (datnav/base/heap.h)
  torch::set_num_threads(1);
  return true;
}();

// A frame with structure (a smooth pattern plus noise), 300 x 300 RGB.
const std::vector<std::uint8_t>& frame() {
  static const std::vector<std::uint8_t> rgb = [] {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> noise(0, 40);
    std::vector<std::uint8_t> out(300 * 300 * 3);
    for (int y = 0; y < 300; ++y)
      for (int x = 0; x < 300; ++x)
        for (int c = 0; c < 3; ++c)
          out[(y * 300 + x) * 3 + c] =
              static_cast<std::uint8_t>((x * (c + 1) + y * (3 - c)) % 200 + noise(rng));
    return out;
  }();
  return rgb;
}

ConvBackend backend_of(int arg) {
  return arg == 0 ? ConvBackend::kTorch : arg == 1 ? ConvBackend::kDirect : ConvBackend::kWinograd;
}
const char* kPaths[] = {"torch", "onednn_direct", "onednn_winograd"};

void BM_LearnedDetector(benchmark::State& state) {
  auto detector = make_learned_detector_on(DATNAV_SOURCE_DIR "/models/detector-cpu.pt",
                                           ai2thor_target_set(), backend_of(state.range(0)));
  if (!detector) {
    state.SkipWithError(detector.error().message.c_str());
    return;
  }
  Detections rows;
  std::vector<float> appearance;
  for (auto _ : state) {
    (*detector)->detect(frame().data(), 300, 300, rows, appearance);
    benchmark::DoNotOptimize(rows.data());
  }
  state.SetLabel(kPaths[state.range(0)]);
}
BENCHMARK(BM_LearnedDetector)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

void BM_ImageEncoder(benchmark::State& state) {
  auto encoder = make_cnn_encoder_on(DATNAV_SOURCE_DIR "/models/encoder-cpu.pt",
                                     "builtin:encoder-cpu", 32, 7, backend_of(state.range(0)));
  if (!encoder) {
    state.SkipWithError(encoder.error().message.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize((*encoder)->encode(frame().data(), 300, 300));
  state.SetLabel(kPaths[state.range(0)]);
}
BENCHMARK(BM_ImageEncoder)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

// 300 -> 160 (the detector's input) and 300 -> 96 (the encoder's).
void BM_PreprocessRgb(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(preprocess_rgb(frame().data(), 300, 300, size));
}
BENCHMARK(BM_PreprocessRgb)->Arg(160)->Arg(96)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
