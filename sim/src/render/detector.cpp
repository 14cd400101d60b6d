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

Detector::Detector(const Scene& scene, const DetectorConfig& config)
    : config_(config), rows_(scene.targets().size()) {
  for (const auto& o : scene.objects) {
    const auto index = scene.targets().index(o.category);
    category_of_.push_back(index ? *index : -1);
  }
}

Detections Detector::detect(const Frame& frame, std::uint64_t frame_key) const {
  Detections out(static_cast<std::size_t>(rows_));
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
  for (int c = 0; c < rows_; ++c) {
    if (out[c].present)
      out[c].confidence =
          clean_detection_confidence(out[c].pixels, frame.width, frame.height, config_);
  }
  return apply_detection_noise(out, frame.width, frame.height, frame_key, config_);
}

float clean_detection_confidence(int pixels, int width, int height, const DetectorConfig& config) {
  const float image = float(std::max(width * height, 1));
  return 1.0f - std::exp(-(pixels / image) / config.area_scale);
}

Detections apply_detection_noise(Detections out, int width, int height, std::uint64_t frame_key,
                                 const DetectorConfig& config) {
  const std::uint64_t base = splitmix(config.seed ^ splitmix(frame_key));
  for (std::size_t c = 0; c < out.size(); ++c) {
    Detection& d = out[c];
    Stream rng{splitmix(base + c)};
    if (d.present) {
      if (config.miss_rate > 0 && rng.uniform() < config.miss_rate) {
        d = Detection{};
        continue;
      }
      if (config.box_jitter > 0) {
        const float w = d.box[2] - d.box[0], h = d.box[3] - d.box[1];
        for (int k = 0; k < 4; ++k) d.box[k] += rng.normal() * config.box_jitter * (k % 2 ? h : w);
        d.box[0] = std::clamp(d.box[0], 0.0f, float(width));
        d.box[2] = std::clamp(d.box[2], 0.0f, float(width));
        d.box[1] = std::clamp(d.box[1], 0.0f, float(height));
        d.box[3] = std::clamp(d.box[3], 0.0f, float(height));
        if (d.box[2] < d.box[0]) std::swap(d.box[0], d.box[2]);
        if (d.box[3] < d.box[1]) std::swap(d.box[1], d.box[3]);
      }
      if (config.confidence_noise > 0)
        d.confidence =
            std::clamp(d.confidence + rng.normal() * config.confidence_noise, 0.0f, 1.0f);
    } else if (config.false_positive_rate > 0 && rng.uniform() < config.false_positive_rate) {
      // A box of 5-30 % of the image side at a uniform place.
      const float w = width * (0.05f + 0.25f * rng.uniform());
      const float h = height * (0.05f + 0.25f * rng.uniform());
      const float x = (width - w) * rng.uniform();
      const float y = (height - h) * rng.uniform();
      d.present = true;
      d.object = -1;
      d.box = {x, y, x + w, y + h};
      d.confidence = config.false_positive_max_confidence * rng.uniform();
    }
  }
  return out;
}

}  // namespace datnav
