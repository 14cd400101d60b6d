#include "datnav/eval/detector_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "datnav/agent/agent.h"
#include "datnav/nav/world.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"

namespace datnav {
namespace {

int size_class(int pixels) { return pixels < 32 * 32 ? 0 : pixels < 96 * 96 ? 1 : 2; }

// All-point interpolated AP of (score, correct) pairs against `positives`.
double average_precision(std::vector<std::pair<float, bool>> hits, int positives) {
  if (positives <= 0) return -1;
  std::stable_sort(hits.begin(), hits.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> precision, recall;
  int tp = 0;
  for (std::size_t k = 0; k < hits.size(); ++k) {
    tp += hits[k].second ? 1 : 0;
    precision.push_back(static_cast<double>(tp) / static_cast<double>(k + 1));
    recall.push_back(static_cast<double>(tp) / positives);
  }
  // Precision made monotone from the right, integrated over recall steps.
  for (std::size_t k = precision.size(); k-- > 1;)
    precision[k - 1] = std::max(precision[k - 1], precision[k]);
  double ap = 0, previous = 0;
  for (std::size_t k = 0; k < recall.size(); ++k) {
    ap += (recall[k] - previous) * precision[k];
    previous = recall[k];
  }
  return ap;
}

}  // namespace

double box_iou(const std::array<float, 4>& a, const std::array<float, 4>& b) {
  const double iw = std::min(a[2], b[2]) - std::max(a[0], b[0]);
  const double ih = std::min(a[3], b[3]) - std::max(a[1], b[1]);
  if (iw <= 0 || ih <= 0) return 0;
  const double inter = iw * ih;
  const double ua =
      double(a[2] - a[0]) * double(a[3] - a[1]) + double(b[2] - b[0]) * double(b[3] - b[1]) - inter;
  return ua > 0 ? inter / ua : 0;
}

DetectionFigures score_detections(const std::vector<FrameTruth>& truth,
                                  const std::vector<Detections>& rows, const TargetSet& targets,
                                  float seen_confidence, int min_pixels) {
  const int categories = targets.size();
  DetectionFigures f;
  f.min_pixels = std::max(min_pixels, 1);
  f.frames = static_cast<int>(std::min(truth.size(), rows.size()));
  for (int c = 0; c < categories; ++c) f.categories.emplace_back(targets[c]);
  f.positives.assign(static_cast<std::size_t>(categories), 0);
  f.ap.assign(static_cast<std::size_t>(categories), -1);
  std::vector<std::vector<std::pair<float, bool>>> hits(static_cast<std::size_t>(categories));
  std::array<int, 3> recalled{0, 0, 0};
  int false_positives = 0;
  std::array<double, 10> bin_confidence{}, bin_correct{};
  std::array<int, 10> bin_count{};
  for (int i = 0; i < f.frames; ++i) {
    const FrameTruth& t = truth[static_cast<std::size_t>(i)];
    const Detections& r = rows[static_cast<std::size_t>(i)];
    for (int c = 0; c < categories; ++c) {
      int largest = 0;
      for (const auto& b : t)
        if (b.category == c && std::max(b.pixels, 1) >= f.min_pixels)
          largest = std::max(largest, std::max(b.pixels, 1));
      if (largest > 0) {
        ++f.positives[static_cast<std::size_t>(c)];
        ++f.size_positives[static_cast<std::size_t>(size_class(largest))];
      }
      if (c >= static_cast<int>(r.size()) || !r[static_cast<std::size_t>(c)].present) continue;
      const Detection& d = r[static_cast<std::size_t>(c)];
      bool correct = false, ignored = false;
      for (const auto& b : t) {
        if (b.category != c || box_iou(d.box, b.box) < 0.5) continue;
        (std::max(b.pixels, 1) >= f.min_pixels ? correct : ignored) = true;
      }
      if (!correct && ignored) continue;
      hits[static_cast<std::size_t>(c)].emplace_back(d.confidence, correct);
      ++f.present_rows;
      const int bin = std::clamp(static_cast<int>(d.confidence * 10.0f), 0, 9);
      bin_confidence[static_cast<std::size_t>(bin)] += d.confidence;
      bin_correct[static_cast<std::size_t>(bin)] += correct ? 1.0 : 0.0;
      ++bin_count[static_cast<std::size_t>(bin)];
      if (d.confidence > seen_confidence) {
        if (correct && largest > 0) ++recalled[static_cast<std::size_t>(size_class(largest))];
        if (!correct) ++false_positives;
      }
    }
  }
  double ap_sum = 0;
  int with_positives = 0;
  for (int c = 0; c < categories; ++c) {
    f.ap[static_cast<std::size_t>(c)] = average_precision(hits[static_cast<std::size_t>(c)],
                                                          f.positives[static_cast<std::size_t>(c)]);
    if (f.positives[static_cast<std::size_t>(c)] > 0) {
      ap_sum += f.ap[static_cast<std::size_t>(c)];
      ++with_positives;
    }
  }
  f.mean_ap = with_positives ? ap_sum / with_positives : 0;
  for (int s = 0; s < 3; ++s)
    f.recall[static_cast<std::size_t>(s)] =
        f.size_positives[static_cast<std::size_t>(s)]
            ? static_cast<double>(recalled[static_cast<std::size_t>(s)]) /
                  f.size_positives[static_cast<std::size_t>(s)]
            : 0;
  f.false_positives_per_frame = f.frames ? static_cast<double>(false_positives) / f.frames : 0;
  for (int b = 0; b < 10; ++b) {
    if (bin_count[static_cast<std::size_t>(b)] == 0) continue;
    const double n = bin_count[static_cast<std::size_t>(b)];
    f.ece += n / std::max(f.present_rows, 1) *
             std::abs(bin_correct[static_cast<std::size_t>(b)] / n -
                      bin_confidence[static_cast<std::size_t>(b)] / n);
  }
  return f;
}

Expected<std::vector<DetectionFigures>> evaluate_detectors(
    const std::vector<std::string>& scenes, const std::vector<DetectorSpec>& specs,
    const DetectorEvalConfig& config, const std::function<void(const std::string&)>& progress) {
  if (scenes.empty()) return make_error("eval-detector", "no scene");
  if (specs.empty()) return make_error("eval-detector", "no detector");
  if (config.frames < 1 || config.render_size < 16)
    return make_error("eval-detector", "--frames must be >= 1 and --size >= 16");
  using Clock = std::chrono::steady_clock;
  std::vector<FrameTruth> truth;
  std::vector<std::vector<Detections>> rows(specs.size());
  std::vector<double> seconds(specs.size(), 0.0);
  const TargetSet* targets = nullptr;
  const int n = static_cast<int>(scenes.size());
  for (int s = 0; s < n; ++s) {
    const std::string& path = scenes[static_cast<std::size_t>(s)];
    const int want = config.frames / n + (s < config.frames % n ? 1 : 0);
    if (want == 0) continue;
    auto world = open_world(path);
    if (!world) return world.error();
    const Scene& scene = *(*world)->scene;
    if (targets && targets->name != scene.targets().name)
      return make_error(path, "uses the " + std::string(scene.targets().name) +
                                  " target set, the scenes before it " +
                                  std::string(targets->name));
    targets = &scene.targets();
    RenderConfig rc;
    rc.set_image_size(config.render_size);
    auto renderer = Renderer::create(scene, rc);
    if (!renderer) return make_error(path, renderer.error().message);
    std::vector<Detector> rule;
    std::vector<std::unique_ptr<PixelDetector>> pixel;
    for (const auto& spec : specs) {
      DetectorConfig dc = spec.kind == DetectorSpec::Kind::Noisy ? spec.noise : DetectorConfig{};
      dc.seed = config.seed;
      rule.emplace_back(scene, dc);
      if (spec.kind == DetectorSpec::Kind::Learned) {
        auto made = make_pixel_detector(spec.file, scene.targets());
        if (!made) return made.error();
        pixel.push_back(std::move(made).value());
      } else {
        pixel.push_back(nullptr);
      }
    }
    const int states = (*world)->graph.state_count();
    if (states == 0) return make_error(path, "no reachable state");
    const std::string key = "eval-detector/" + std::filesystem::path(path).filename().string();
    const std::vector<int> order = keyed_permutation(config.seed, key, states);
    for (int k = 0; k < want; ++k) {
      const int state = order[static_cast<std::size_t>(k % states)];
      const Frame& frame = renderer->render((*world)->graph.pose(state), (*world)->protocol,
                                            kSensorRgb | kSensorInstance);
      FrameTruth t = frame_truth(frame, scene);
      truth.push_back(std::move(t));
      const std::uint64_t frame_key = keyed_random(config.seed, key, 1000000u + k);
      for (std::size_t d = 0; d < specs.size(); ++d) {
        const auto start = Clock::now();
        Detections r;
        if (pixel[d]) {
          std::vector<float> appearance;
          pixel[d]->detect(frame.rgb.data(), frame.width, frame.height, r, appearance);
        } else {
          r = rule[d].detect(frame, frame_key);
        }
        seconds[d] += std::chrono::duration<double>(Clock::now() - start).count();
        rows[d].push_back(std::move(r));
      }
    }
    if (progress)
      progress("scene " + std::to_string(s + 1) + "/" + std::to_string(n) + " (" +
               std::filesystem::path(path).filename().string() + "): " +
               std::to_string(truth.size()) + "/" + std::to_string(config.frames) + " frames");
  }
  std::vector<DetectionFigures> out;
  for (std::size_t d = 0; d < specs.size(); ++d) {
    DetectionFigures f =
        score_detections(truth, rows[d], *targets, config.seen_confidence, config.min_pixels);
    f.detector = specs[d].text();
    f.ms_per_frame = truth.empty() ? 0 : 1000.0 * seconds[d] / static_cast<double>(truth.size());
    out.push_back(std::move(f));
  }
  return out;
}

std::string detection_figures_markdown(const std::vector<DetectionFigures>& figures) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  auto pct = [&](double v) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(1);
    s << 100.0 * v;
    return s.str();
  };
  if (figures.empty()) return "";
  const auto& first = figures.front();
  out << "| detector | mAP@0.5 | recall small (" << first.size_positives[0] << ") | medium ("
      << first.size_positives[1] << ") | large (" << first.size_positives[2]
      << ") | FP / frame | ECE | ms / frame |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& f : figures) {
    out.precision(2);
    out << "| " << f.detector << " | " << pct(f.mean_ap) << " | " << pct(f.recall[0]) << " | "
        << pct(f.recall[1]) << " | " << pct(f.recall[2]) << " | " << f.false_positives_per_frame
        << " | " << f.ece << " | " << f.ms_per_frame << " |\n";
  }
  out << "\nAP@0.5 per category (positives in " << first.frames << " frames";
  if (first.min_pixels > 1) out << "; instances under " << first.min_pixels << " pixels ignored";
  out << "):\n\n| category | positives |";
  for (const auto& f : figures) out << " " << f.detector << " |";
  out << "\n|---|---|";
  for (std::size_t d = 0; d < figures.size(); ++d) out << "---|";
  out << "\n";
  for (std::size_t c = 0; c < first.categories.size(); ++c) {
    out << "| " << first.categories[c] << " | " << first.positives[c] << " |";
    for (const auto& f : figures)
      out << " " << (f.ap[c] < 0 ? std::string("-") : pct(f.ap[c])) << " |";
    out << "\n";
  }
  return out.str();
}

}  // namespace datnav
