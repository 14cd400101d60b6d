// How well a detector (oracle, noisy or learned: detector.h's DetectorSpec)
// finds the target categories in rendered frames: `datnav eval-detector`.
//
// The unit is a detector row: one (frame, category) pair. A pair is a positive
// when at least one instance of the category has mask pixels in the frame
// (its size: the pixels of its largest instance); a present row is correct
// when its box overlaps the box of some instance of its category with
// IoU >= 0.5. From these (docs/detector.md):
//   AP@0.5 per category: all-point interpolated average precision of the
//     present rows ranked by confidence, against the category's positives;
//   recall by size: the share of positives whose row is correct and "seen"
//     (confidence > seen_confidence, DAT's rule), for small (< 32^2 pixels),
//     medium (< 96^2) and large positives (COCO's areas, at the render size);
//   false positives per frame: seen rows that are not correct;
//   ECE: expected calibration error of the present rows' confidences against
//     being correct (10 equal-width bins).
// With min_pixels > 1, instances of fewer mask pixels are ignored (COCO's
// "crowd" rule): they make no positive, and a row that matches only such an
// instance counts neither as correct nor as false.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datnav/base/categories.h"
#include "datnav/base/expected.h"
#include "datnav/render/detector.h"

namespace datnav {

struct DetectionFigures {
  std::string detector;  // the spec's text
  int frames = 0;
  std::vector<std::string> categories;         // the target set's, in order
  std::vector<int> positives;                  // per category
  std::vector<double> ap;                      // per category; -1 without positives
  double mean_ap = 0;                          // over categories with positives
  std::array<int, 3> size_positives{0, 0, 0};  // small, medium, large
  std::array<double, 3> recall{0, 0, 0};       // by size (seen and correct)
  double false_positives_per_frame = 0;
  double ece = 0;
  int present_rows = 0;  // scored (not ignored) present rows
  int min_pixels = 1;
  double ms_per_frame = 0;  // detect() wall time per frame (eval-detector only)
};

// Intersection over union of two xyxy boxes (0 when either is empty).
double box_iou(const std::array<float, 4>& a, const std::array<float, 4>& b);

// Scores `rows[f]` (the detector's rows of frame f) against `truth[f]`.
DetectionFigures score_detections(const std::vector<FrameTruth>& truth,
                                  const std::vector<Detections>& rows, const TargetSet& targets,
                                  float seen_confidence = 0.4f, int min_pixels = 1);

struct DetectorEvalConfig {
  int frames = 1000;       // rendered frames in all, spread evenly over the scenes
  int render_size = 300;   // pixels (the eval default)
  std::uint64_t seed = 0;  // which reachable states are rendered; the noisy detector's key
  float seen_confidence = 0.4f;
  int min_pixels = 1;  // smaller instances are ignored (score_detections)
};

// Renders config.frames reachable states of `scenes` (scene folders of one
// target set), runs every detector of `specs` on the same frames and scores
// them. Fails naming a scene, or a spec's file, that cannot be opened.
Expected<std::vector<DetectionFigures>> evaluate_detectors(
    const std::vector<std::string>& scenes, const std::vector<DetectorSpec>& specs,
    const DetectorEvalConfig& config, const std::function<void(const std::string&)>& progress = {});

// A Markdown table of the figures (one row per detector, then AP per category).
std::string detection_figures_markdown(const std::vector<DetectionFigures>& figures);

}  // namespace datnav
