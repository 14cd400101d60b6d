#include "datnav/sim/detector.h"
#include "datnav/sim/random.h"

#include <algorithm>
#include <cmath>

#include "datnav/sim/pixel_visibility.h"

namespace datnav {
namespace {

constexpr auto splitmix = splitmix64;  // datnav/sim/random.h

// Counter-based stream: draw k of the stream (seed, frame, category).
struct Stream {
  std::uint64_t key;
  std::uint64_t counter = 0;
  float uniform() {  // (0, 1)
    return (float(splitmix(key + 0x632BE59BD9B4E019ull * ++counter) >> 40) + 0.5f) / float(1 << 24);
  }
  float normal() {  // Box-Muller
    const float u = uniform(), v = uniform();
    return std::sqrt(-2.0f * std::log(u)) * std::cos(2.0f * float(M_PI) * v);
  }
};

}  // namespace

Detector::Detector(const Scene& scene, const DetectorConfig& config) : config_(config) {
  for (const auto& o : scene.objects) {
    const auto index = target_category_index(o.category);
    category_of_.push_back(index ? *index : -1);
  }
}

Detections Detector::detect(const Frame& frame, std::uint64_t frame_key) const {
  Detections out{};
  const int objects = int(category_of_.size());
  const auto counts = count_object_pixels(frame, objects, 0.0f);
  for (int o = 0; o < objects; ++o) {
    const int c = category_of_[o];
    if (c < 0 || counts[o].pixels < std::max(config_.min_pixels, 1)) continue;
    if (counts[o].pixels <= out[c].pixels) continue;  // keep the largest instance
    Detection& d = out[c];
    d.present = true;
    d.object = o;
    d.pixels = counts[o].pixels;
    d.box = {float(counts[o].x0), float(counts[o].y0), float(counts[o].x1), float(counts[o].y1)};
  }
  const float image = float(std::max(frame.width * frame.height, 1));
  const std::uint64_t base = splitmix(config_.seed ^ splitmix(frame_key));
  for (int c = 0; c < kNumTargetCategories; ++c) {
    Detection& d = out[c];
    Stream rng{splitmix(base + std::uint64_t(c))};
    if (d.present) {
      d.confidence = 1.0f - std::exp(-(d.pixels / image) / config_.area_scale);
      if (config_.miss_rate > 0 && rng.uniform() < config_.miss_rate) {
        d = Detection{};
        continue;
      }
      if (config_.box_jitter > 0) {
        const float w = d.box[2] - d.box[0], h = d.box[3] - d.box[1];
        for (int k = 0; k < 4; ++k) d.box[k] += rng.normal() * config_.box_jitter * (k % 2 ? h : w);
        d.box[0] = std::clamp(d.box[0], 0.0f, float(frame.width));
        d.box[2] = std::clamp(d.box[2], 0.0f, float(frame.width));
        d.box[1] = std::clamp(d.box[1], 0.0f, float(frame.height));
        d.box[3] = std::clamp(d.box[3], 0.0f, float(frame.height));
        if (d.box[2] < d.box[0]) std::swap(d.box[0], d.box[2]);
        if (d.box[3] < d.box[1]) std::swap(d.box[1], d.box[3]);
      }
      if (config_.confidence_noise > 0)
        d.confidence =
            std::clamp(d.confidence + rng.normal() * config_.confidence_noise, 0.0f, 1.0f);
    } else if (config_.false_positive_rate > 0 && rng.uniform() < config_.false_positive_rate) {
      // A box of 5-30 % of the image side at a uniform place.
      const float w = frame.width * (0.05f + 0.25f * rng.uniform());
      const float h = frame.height * (0.05f + 0.25f * rng.uniform());
      const float x = (frame.width - w) * rng.uniform();
      const float y = (frame.height - h) * rng.uniform();
      d.present = true;
      d.object = -1;
      d.box = {x, y, x + w, y + h};
      d.confidence = config_.false_positive_max_confidence * rng.uniform();
    }
  }
  return out;
}

}  // namespace datnav
