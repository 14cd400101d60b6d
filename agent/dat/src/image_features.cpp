#include "datnav/dat/image_features.h"

#include <cassert>
#include <cmath>
#include <random>

namespace datnav::dat {
namespace {

constexpr int kStats = 7;

std::vector<float> projection(int channels) {
  std::mt19937 rng(20230201u);  // fixed: the encoder must be the same in every run
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> w(static_cast<std::size_t>(channels) * kStats);
  for (auto& v : w) v = normal(rng);
  return w;
}

}  // namespace

std::vector<float> cell_colour_features(const std::uint8_t* rgb, int width, int height,
                                        int channels, int grid) {
  assert(channels > 0 && grid > 0);
  std::vector<float> out(static_cast<std::size_t>(channels) * grid * grid, 0.0f);
  if (rgb == nullptr || width <= 0 || height <= 0) return out;
  const auto w = projection(channels);
  for (int gy = 0; gy < grid; ++gy) {
    for (int gx = 0; gx < grid; ++gx) {
      const int x0 = gx * width / grid, x1 = std::max(x0 + 1, (gx + 1) * width / grid);
      const int y0 = gy * height / grid, y1 = std::max(y0 + 1, (gy + 1) * height / grid);
      double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
      int n = 0;
      for (int y = y0; y < std::min(y1, height); ++y) {
        for (int x = x0; x < std::min(x1, width); ++x) {
          const std::uint8_t* p = rgb + (static_cast<std::size_t>(y) * width + x) * 3;
          for (int k = 0; k < 3; ++k) {
            const double v = p[k] / 255.0;
            sum[k] += v;
            sum2[k] += v * v;
          }
          ++n;
        }
      }
      float stats[kStats];
      for (int k = 0; k < 3; ++k) {
        const double mean = n ? sum[k] / n : 0.0;
        stats[k] = static_cast<float>(mean);
        stats[3 + k] =
            static_cast<float>(n ? std::sqrt(std::max(0.0, sum2[k] / n - mean * mean)) : 0.0);
      }
      stats[6] = 1.0f;
      for (int c = 0; c < channels; ++c) {
        float v = 0;
        for (int k = 0; k < kStats; ++k)
          v += w[static_cast<std::size_t>(c) * kStats + k] * stats[k];
        out[(static_cast<std::size_t>(c) * grid + gy) * grid + gx] = std::max(0.0f, v);
      }
    }
  }
  return out;
}

}  // namespace datnav::dat
