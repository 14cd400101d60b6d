// Drawing shared by the trajectory figures and the episode videos (private to
// datnav_eval). Pictures are drawn in RGB channel order (cv::Scalar(r, g, b));
// only the PNG encoder swaps to OpenCV's BGR.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "datnav/base/categories.h"
#include "datnav/pictures/trajectory_figure.h"
#include "datnav/render/detector.h"

namespace datnav::figure {

// Stroke widths and text sizes for a map resolution: a map at 100 pixels per
// metre gets 3-pixel lines and 9-pixel markers; text never shrinks below a
// readable size.
struct Strokes {
  int line = 3;
  int thin = 1;
  int marker = 9;
  double font = 0.5;
  int font_thickness = 1;
  int text_height = 12;  // pixels of one text line, gap included
};
Strokes strokes_for(float pixels_per_metre);

inline cv::Scalar scalar(const Colour& c) { return cv::Scalar(c[0], c[1], c[2]); }

cv::Mat to_mat(const Picture& picture);  // RGB copy
Picture to_picture(const cv::Mat& rgb);

// What to draw of a path: the first `steps` actions of `path` (all when
// steps < 0 or beyond L), with its phase boundary and first sights.
struct PathDrawing {
  const EpisodePath* path = nullptr;
  int steps = -1;
  int phase_step = -1;  // search phase ends after this many actions (-1: never seen)
  int seen_gt = -1, seen_detector = -1;
  Colour search = kSearchColour, navigate = kNavigateColour;
  Eigen::Vector2f offset_m{0, 0};  // drawn shifted by this (comparisons), m
  bool final_marker = true;
  bool success = false;
};

// Positions of `map` in `image` start at pixel `offset`.
struct MapPlacement {
  const BaseMap* map = nullptr;
  cv::Point offset{0, 0};
  cv::Point2f pixel(float x, float z) const;
};

// Goal positions shaded, reachable positions dotted, objects outlined (the
// target category's thick in kTargetColour).
void draw_scene_marks(cv::Mat& image, const MapPlacement& at, const World& world,
                      const std::string& target, const std::vector<std::uint8_t>& goal,
                      const Strokes& s);
void draw_path(cv::Mat& image, const MapPlacement& at, const World& world,
               const PathDrawing& drawing, const Strokes& s);

// Text lines of `s`'s size; returns the height used.
int draw_text_lines(cv::Mat& image, cv::Point top_left, const std::vector<std::string>& lines,
                    const Strokes& s, const cv::Scalar& colour = cv::Scalar(0, 0, 0));
int text_width(const std::string& text, const Strokes& s);

// The legend as a strip `width` wide (entries wrapped into rows); `compare`
// adds the second agent's colours and the differing-step ring.
cv::Mat legend_strip(int width, const Strokes& s, bool compare);

// A white canvas with `rgb` pasted at (x, y).
void paste(cv::Mat& canvas, const cv::Mat& rgb, int x, int y);

// A first-person view with the detector's rows: each present row's box
// (scaled by sx, sy from the rendered pixels to the view's), labelled with its
// category and confidence; the target's row red and thicker, the others yellow.
void draw_detections(cv::Mat& view, const Detections& rows, double sx, double sy,
                     const TargetSet& targets, int target, const Strokes& s);

}  // namespace datnav::figure
