#include "datnav/render/detector.h"
#include "datnav/base/random.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "datnav/base/file_io.h"
#include "datnav/render/pixel_visibility.h"

namespace datnav {
namespace {

constexpr auto splitmix = splitmix64;  // datnav/base/random.h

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
  const auto counts = count_object_pixels(frame, objects);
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

FrameTruth frame_truth(const Frame& frame, const Scene& scene) {
  const auto counts = count_object_pixels(frame, static_cast<int>(scene.objects.size()));
  FrameTruth out;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const auto row = scene.targets().index(scene.objects[o].category);
    if (!row || counts[o].pixels < 1) continue;
    out.push_back(
        {*row,
         {float(counts[o].x0), float(counts[o].y0), float(counts[o].x1), float(counts[o].y1)},
         counts[o].pixels});
  }
  return out;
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

namespace datnav {
namespace {

std::string format_number(float value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", static_cast<double>(value));
  return text;
}

std::mutex& factory_mutex() {
  static std::mutex mutex;
  return mutex;
}
PixelDetectorFactory& factory_slot() {
  static PixelDetectorFactory factory;
  return factory;
}

// The bytes of a file; nullopt when it cannot be read.
std::optional<std::string> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace

Expected<std::string> shipped_detector_file(const std::string& name) {
  auto file = find_model_file(name);
  if (!file)
    return make_error("--detector learned", "the shipped detector: " + file.error().message);
  return file;
}

std::string shipped_detector_name(const std::string& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) return {};
  std::optional<std::string> bytes;
  for (const char* name : {kShippedDetector, kShippedRobothorDetector}) {
    auto shipped = find_model_file(name);
    if (!shipped || std::filesystem::file_size(*shipped, ec) != size || ec) continue;
    if (!bytes) bytes = file_bytes(file);
    const auto theirs = file_bytes(*shipped);
    if (bytes && theirs && *bytes == *theirs) return name;
  }
  return {};
}

std::string DetectorSpec::text() const {
  switch (kind) {
    case Kind::Oracle:
      return "oracle";
    case Kind::Learned: {
      const std::string shipped = shipped_detector_name(file);
      if (shipped == kShippedDetector) return "learned";
      return "learned:" + (shipped.empty() ? file : "builtin:" + shipped);
    }
    case Kind::Noisy:
      break;
  }
  return "noisy:miss=" + format_number(noise.miss_rate) +
         ",jitter=" + format_number(noise.box_jitter) +
         ",conf=" + format_number(noise.confidence_noise) +
         ",fp=" + format_number(noise.false_positive_rate);
}

Expected<DetectorSpec> parse_detector_spec(const std::string& text) {
  const std::string where = "--detector \"" + text + "\"";
  const std::string accepted =
      "expected oracle, noisy[:miss=M,jitter=J,conf=C,fp=F] (each 0..1), learned (the shipped "
      "models/detector-cpu.pt), learned:builtin:NAME (models/NAME.pt) or learned:FILE";
  DetectorSpec spec;
  if (text == "oracle") return spec;
  if (text == "learned") {
    auto file = shipped_detector_file();
    if (!file) return make_error(where, file.error().message + "; or pass learned:FILE");
    spec.kind = DetectorSpec::Kind::Learned;
    spec.file = *file;
    return spec;
  }
  if (text.rfind("learned:builtin:", 0) == 0) {
    auto file = shipped_detector_file(text.substr(16));
    if (!file) return make_error(where, file.error().message);
    spec.kind = DetectorSpec::Kind::Learned;
    spec.file = *file;
    return spec;
  }
  if (text.rfind("learned:", 0) == 0) {
    spec.kind = DetectorSpec::Kind::Learned;
    spec.file = text.substr(8);
    if (spec.file.empty()) return make_error(where, "learned: needs a FILE; " + accepted);
    // A checkpoint records the path it was trained with: on another machine a
    // missing file named like a shipped detector is that shipped detector.
    std::error_code ec;
    if (!std::filesystem::exists(spec.file, ec)) {
      const std::string stem = std::filesystem::path(spec.file).stem().string();
      const std::string name = std::filesystem::path(spec.file).filename().string();
      for (const char* shipped : {kShippedDetector, kShippedRobothorDetector}) {
        if (name != std::string(shipped) + ".pt") continue;
        if (auto found = find_model_file(stem)) spec.file = *found;
      }
    }
    return spec;
  }
  if (text != "noisy" && text.rfind("noisy:", 0) != 0) return make_error(where, accepted);
  spec.kind = DetectorSpec::Kind::Noisy;
  spec.noise.miss_rate = kNoisyMiss;
  spec.noise.box_jitter = kNoisyJitter;
  spec.noise.confidence_noise = kNoisyConfidence;
  spec.noise.false_positive_rate = kNoisyFalsePositive;
  if (text == "noisy") return spec;
  std::string rest = text.substr(6);
  if (rest.empty()) return make_error(where, "noisy: needs key=value pairs; " + accepted);
  std::size_t begin = 0;
  while (begin <= rest.size()) {
    const std::size_t end = std::min(rest.find(',', begin), rest.size());
    const std::string item = rest.substr(begin, end - begin);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
      return make_error(where, "\"" + item + "\" is not key=value; " + accepted);
    const std::string key = item.substr(0, eq), value_text = item.substr(eq + 1);
    char* parsed_end = nullptr;
    const float value = std::strtof(value_text.c_str(), &parsed_end);
    if (parsed_end != value_text.c_str() + value_text.size() || !std::isfinite(value) ||
        value < 0.0f || value > 1.0f)
      return make_error(where, key + "=" + value_text + " is not a number in 0..1");
    if (key == "miss")
      spec.noise.miss_rate = value;
    else if (key == "jitter")
      spec.noise.box_jitter = value;
    else if (key == "conf")
      spec.noise.confidence_noise = value;
    else if (key == "fp")
      spec.noise.false_positive_rate = value;
    else
      return make_error(where, "unknown key \"" + key + "\"; " + accepted);
    begin = end + 1;
  }
  return spec;
}

namespace {

// Whether two detector files hold the same bytes (by name when one cannot be
// read). Every cached environment a training slot opens asks this, so the
// answer is kept per pair of files, as long as neither file changes (size and
// modification time).
bool same_detector_files(const std::string& a_file, const std::string& b_file) {
  namespace fs = std::filesystem;
  auto stamp = [](const std::string& file) {
    std::error_code ec, ec2;
    const auto size = fs::file_size(file, ec);
    const auto time = fs::last_write_time(file, ec2);
    return ec || ec2 ? std::string()
                     : std::to_string(size) + ":" + std::to_string(time.time_since_epoch().count());
  };
  const std::string sa = stamp(a_file), sb = stamp(b_file);
  const std::string key = a_file + '\n' + sa + '\n' + b_file + '\n' + sb;
  static std::mutex mutex;
  static std::map<std::string, bool> known;
  if (!sa.empty() && !sb.empty()) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (const auto it = known.find(key); it != known.end()) return it->second;
  }
  const auto a = file_bytes(a_file), b = file_bytes(b_file);
  const bool same = a && b ? *a == *b : fs::path(a_file).filename() == fs::path(b_file).filename();
  if (a && b && !sa.empty() && !sb.empty()) {
    const std::lock_guard<std::mutex> lock(mutex);
    known[key] = same;
  }
  return same;
}

}  // namespace

Expected<bool> check_same_detector(const std::string& who, const std::string& trained,
                                   const DetectorSpec& run) {
  auto want = parse_detector_spec(trained);
  if (!want) return make_error(who, "records a bad detector: " + want.error().message);
  bool same = want->kind == run.kind;
  if (same && run.kind == DetectorSpec::Kind::Noisy) same = want->text() == run.text();
  if (same && run.kind == DetectorSpec::Kind::Learned)
    same = same_detector_files(want->file, run.file);
  if (!same)
    return make_error(who, "was trained with --detector " + want->text() + " but the run uses " +
                               run.text() + " (pass --detector " + want->text() + ")");
  return true;
}

void register_pixel_detector_factory(PixelDetectorFactory factory) {
  const std::lock_guard<std::mutex> lock(factory_mutex());
  factory_slot() = std::move(factory);
}

Expected<std::unique_ptr<PixelDetector>> make_pixel_detector(const std::string& file,
                                                             const TargetSet& targets) {
  PixelDetectorFactory factory;
  {
    const std::lock_guard<std::mutex> lock(factory_mutex());
    factory = factory_slot();
  }
  if (!factory)
    return make_error("learned:" + file,
                      "this program has no learned detectors (they need a LibTorch build, "
                      "DATNAV_WITH_TORCH=ON)");
  return factory(file, targets);
}

}  // namespace datnav
