#include "datnav/pictures/trajectory_figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/image_codec.h"
#include "datnav/env/environment.h"
#include "datnav/render/renderer.h"
#include "figure_drawing.h"

namespace datnav {

namespace figure {

Strokes strokes_for(float pixels_per_metre) {
  const float u = pixels_per_metre / 100.0f;
  Strokes s;
  s.line = std::max(1, int(std::lround(2.5f * u)));
  s.thin = std::max(1, int(std::lround(1.0f * u)));
  s.marker = std::max(5, int(std::lround(9.0f * u)));
  s.font = 0.5 * std::max(u, 0.7f);
  s.font_thickness = std::max(1, int(std::lround(1.0f * std::max(u, 0.7f))));
  int baseline = 0;
  s.text_height =
      cv::getTextSize("Ag", cv::FONT_HERSHEY_SIMPLEX, s.font, s.font_thickness, &baseline).height +
      baseline + std::max(3, int(4 * u));
  return s;
}

cv::Mat to_mat(const Picture& picture) {
  cv::Mat m(picture.height, picture.width, CV_8UC3);
  std::copy(picture.rgb.begin(), picture.rgb.end(), m.data);
  return m;
}

Picture to_picture(const cv::Mat& rgb) {
  Picture p;
  p.width = rgb.cols;
  p.height = rgb.rows;
  p.rgb.resize(std::size_t(p.width) * p.height * 3);
  const cv::Mat continuous = rgb.isContinuous() ? rgb : rgb.clone();
  std::copy(continuous.data, continuous.data + p.rgb.size(), p.rgb.begin());
  return p;
}

cv::Point2f MapPlacement::pixel(float x, float z) const {
  const Eigen::Vector2f p = map->pixel_of(x, z);
  return {p.x() + offset.x, p.y() + offset.y};
}

namespace {

cv::Point rounded(cv::Point2f p) { return {int(std::lround(p.x)), int(std::lround(p.y))}; }

// Unit heading (x, z) of a yaw in degrees (docs/design.md: yaw 0 along +z, 90 along +x).
Eigen::Vector2f heading(int rotation_deg) {
  const float r = float(rotation_deg) * float(M_PI) / 180.0f;
  return {std::sin(r), std::cos(r)};
}

void blend_rect(cv::Mat& image, cv::Rect r, const cv::Scalar& colour, double alpha) {
  r &= cv::Rect(0, 0, image.cols, image.rows);
  if (r.empty()) return;
  cv::Mat roi = image(r);
  cv::Mat fill(roi.size(), roi.type(), colour);
  cv::addWeighted(fill, alpha, roi, 1.0 - alpha, 0.0, roi);
}

// A pose marker: a filled disc with a heading tick.
void pose_marker(cv::Mat& image, cv::Point2f centre, int rotation, const cv::Scalar& fill,
                 const Strokes& s, float metres_per_pixel) {
  const int radius = std::max(3, int(s.marker * 0.65));
  const Eigen::Vector2f h = heading(rotation);
  const float tick = radius * 1.6f;
  (void)metres_per_pixel;
  cv::line(image, rounded(centre), rounded(centre + cv::Point2f(h.x() * tick, h.y() * tick)),
           cv::Scalar(0, 0, 0), s.line, cv::LINE_AA);
  cv::circle(image, rounded(centre), radius, fill, cv::FILLED, cv::LINE_AA);
  cv::circle(image, rounded(centre), radius, cv::Scalar(0, 0, 0), s.thin, cv::LINE_AA);
}

struct LegendEntry {
  enum Kind { Line, Disc, Marker, Box, Shade, Ring } kind;
  cv::Scalar colour;
  int marker_type = 0;
  std::string label;
};

void draw_swatch(cv::Mat& image, cv::Point at, int size, const LegendEntry& e, const Strokes& s) {
  const cv::Point centre(at.x + size / 2, at.y + size / 2);
  switch (e.kind) {
    case LegendEntry::Line:
      cv::arrowedLine(image, {at.x, centre.y}, {at.x + size, centre.y}, e.colour, s.line,
                      cv::LINE_AA, 0, 0.4);
      break;
    case LegendEntry::Disc:
      cv::circle(image, centre, size / 3, e.colour, cv::FILLED, cv::LINE_AA);
      cv::circle(image, centre, size / 3, cv::Scalar(0, 0, 0), s.thin, cv::LINE_AA);
      break;
    case LegendEntry::Marker:
      cv::drawMarker(image, centre, e.colour, e.marker_type, s.marker, s.line, cv::LINE_AA);
      break;
    case LegendEntry::Box:
      cv::rectangle(image, {at.x + 2, at.y + 2}, {at.x + size - 2, at.y + size - 2}, e.colour,
                    s.line, cv::LINE_AA);
      break;
    case LegendEntry::Shade:
      cv::rectangle(image, {at.x + 2, at.y + 2}, {at.x + size - 2, at.y + size - 2}, e.colour,
                    cv::FILLED);
      break;
    case LegendEntry::Ring:
      cv::circle(image, centre, size / 2 - 1, e.colour, s.line, cv::LINE_AA);
      break;
  }
}

}  // namespace

void draw_scene_marks(cv::Mat& image, const MapPlacement& at, const World& world,
                      const std::string& target, const std::vector<std::uint8_t>& goal,
                      const Strokes& s) {
  const ProtocolConfig& c = world.protocol;
  const NavGraph& g = world.graph;
  const float half = 0.5f * c.grid_size;
  const int per_position = g.rotations() * g.horizons();
  for (int p = 0; p < g.position_count(); ++p) {
    const GridPosition& gp = g.position(p);
    const float x = gp.ix * c.grid_size, z = gp.iz * c.grid_size;
    bool is_goal = false;
    for (int k = 0; k < per_position && !is_goal; ++k) {
      const std::size_t state = std::size_t(p) * per_position + k;
      is_goal = state < goal.size() && goal[state];
    }
    if (is_goal) {
      const cv::Point a = rounded(at.pixel(x - half, z - half));
      const cv::Point b = rounded(at.pixel(x + half, z + half));
      blend_rect(image, cv::Rect(a, b), scalar(kGoalColour), 0.55);
    }
    cv::circle(image, rounded(at.pixel(x, z)), std::max(1, s.thin), cv::Scalar(150, 150, 150),
               cv::FILLED, cv::LINE_AA);
  }
  for (const SceneObject& o : world.scene->objects) {
    const auto& b = o.world_bounds;
    const cv::Point a = rounded(at.pixel(b.min().x(), b.min().z()));
    const cv::Point z = rounded(at.pixel(b.max().x(), b.max().z()));
    if (o.category == target) continue;
    cv::rectangle(image, a, z, cv::Scalar(110, 110, 110), s.thin, cv::LINE_AA);
  }
  for (const SceneObject& o : world.scene->objects) {  // targets on top of everything else
    if (o.category != target) continue;
    const auto& b = o.world_bounds;
    const cv::Point a = rounded(at.pixel(b.min().x(), b.min().z()));
    const cv::Point z = rounded(at.pixel(b.max().x(), b.max().z()));
    cv::rectangle(image, a, z, scalar(kTargetColour), s.line, cv::LINE_AA);
  }
}

void draw_path(cv::Mat& image, const MapPlacement& at, const World& world, const PathDrawing& d,
               const Strokes& s) {
  const EpisodePath& path = *d.path;
  const ProtocolConfig& c = world.protocol;
  const int total = int(path.actions.size());
  const int steps = d.steps < 0 ? total : std::min(d.steps, total);
  auto where = [&](int step) {
    const AgentPose& p = path.poses[step];
    return at.pixel(p.x(c) + d.offset_m.x(), p.z(c) + d.offset_m.y());
  };
  for (int i = 1; i <= steps; ++i) {
    if (path.actions[i - 1] != Action::MoveAhead) continue;
    if (path.poses[i] == path.poses[i - 1]) continue;  // blocked: a collision mark below
    const bool navigate = d.phase_step >= 0 && i > d.phase_step;
    cv::arrowedLine(image, rounded(where(i - 1)), rounded(where(i)),
                    scalar(navigate ? d.navigate : d.search), s.line, cv::LINE_AA, 0, 0.3);
  }
  pose_marker(image, where(0), path.poses[0].rotation, cv::Scalar(255, 255, 255), s,
              at.map->metres_per_pixel);
  if (d.seen_gt >= 0 && d.seen_gt <= steps)
    cv::drawMarker(image, rounded(where(d.seen_gt)), cv::Scalar(0, 170, 200), cv::MARKER_SQUARE,
                   int(s.marker * 1.5), s.line, cv::LINE_AA);
  if (d.seen_detector >= 0 && d.seen_detector <= steps)
    cv::drawMarker(image, rounded(where(d.seen_detector)), cv::Scalar(200, 0, 200),
                   cv::MARKER_DIAMOND, int(s.marker * 1.5), s.line, cv::LINE_AA);
  if (d.final_marker && steps > 0) {
    const bool done = path.actions[steps - 1] == Action::Done;
    const cv::Scalar fill = !done       ? cv::Scalar(160, 160, 160)
                            : d.success ? cv::Scalar(60, 200, 60)
                                        : cv::Scalar(230, 60, 60);
    pose_marker(image, where(steps), path.poses[steps].rotation, fill, s, at.map->metres_per_pixel);
  }
  // Collisions last: a blocked move never hides under the final pose marker.
  for (int step : path.collision_steps) {
    if (step > steps) continue;
    const AgentPose& p = path.poses[step];
    const Eigen::Vector2f h = heading(p.rotation) * (0.4f * c.grid_size);
    const cv::Point2f centre =
        at.pixel(p.x(c) + d.offset_m.x() + h.x(), p.z(c) + d.offset_m.y() + h.y());
    cv::drawMarker(image, rounded(centre), scalar(kCollisionColour), cv::MARKER_TILTED_CROSS,
                   s.marker, s.line, cv::LINE_AA);
  }
}

int text_width(const std::string& text, const Strokes& s) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, s.font, s.font_thickness, &baseline).width;
}

int draw_text_lines(cv::Mat& image, cv::Point top_left, const std::vector<std::string>& lines,
                    const Strokes& s, const cv::Scalar& colour) {
  int y = top_left.y;
  for (const std::string& line : lines) {
    y += s.text_height;
    cv::putText(image, line, {top_left.x, y - s.text_height / 4}, cv::FONT_HERSHEY_SIMPLEX, s.font,
                colour, s.font_thickness, cv::LINE_AA);
  }
  return y - top_left.y;
}

cv::Mat legend_strip(int width, const Strokes& s, bool compare) {
  std::vector<LegendEntry> entries;
  if (compare) {
    entries.push_back({LegendEntry::Line, scalar(kSearchColour), 0, "A search"});
    entries.push_back({LegendEntry::Line, scalar(kNavigateColour), 0, "A navigate"});
    entries.push_back({LegendEntry::Line, scalar(kOtherSearchColour), 0, "B search"});
    entries.push_back({LegendEntry::Line, scalar(kOtherNavigateColour), 0, "B navigate"});
  } else {
    entries.push_back({LegendEntry::Line, scalar(kSearchColour), 0, "search (before first sight)"});
    entries.push_back({LegendEntry::Line, scalar(kNavigateColour), 0, "navigate (after)"});
  }
  entries.push_back({LegendEntry::Disc, cv::Scalar(255, 255, 255), 0, "start"});
  entries.push_back({LegendEntry::Disc, cv::Scalar(60, 200, 60), 0, "Done, success"});
  entries.push_back({LegendEntry::Disc, cv::Scalar(230, 60, 60), 0, "Done, failure"});
  entries.push_back({LegendEntry::Disc, cv::Scalar(160, 160, 160), 0, "end, no Done"});
  entries.push_back({LegendEntry::Box, scalar(kTargetColour), 0, "target instance"});
  entries.push_back({LegendEntry::Shade, scalar(kGoalColour), 0, "goal positions"});
  entries.push_back(
      {LegendEntry::Marker, cv::Scalar(200, 0, 200), cv::MARKER_DIAMOND, "first sight, detector"});
  entries.push_back({LegendEntry::Marker, cv::Scalar(0, 170, 200), cv::MARKER_SQUARE,
                     "first sight, ground truth"});
  entries.push_back(
      {LegendEntry::Marker, scalar(kCollisionColour), cv::MARKER_TILTED_CROSS, "collision"});
  if (compare)
    entries.push_back({LegendEntry::Ring, cv::Scalar(0, 0, 0), 0, "first differing step"});
  const int swatch = std::max(s.text_height, s.marker * 2);
  const int pad = std::max(4, swatch / 3);
  // Lay out in rows.
  std::vector<std::pair<cv::Point, const LegendEntry*>> placed;
  int x = pad, y = pad;
  for (const LegendEntry& e : entries) {
    const int w = swatch + pad + text_width(e.label, s) + 2 * pad;
    if (x > pad && x + w > width) {
      x = pad;
      y += swatch + pad;
    }
    placed.push_back({{x, y}, &e});
    x += w;
  }
  cv::Mat strip(y + swatch + pad, width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (const auto& [p, e] : placed) {
    draw_swatch(strip, p, swatch, *e, s);
    cv::putText(strip, e->label, {p.x + swatch + pad, p.y + swatch - swatch / 4},
                cv::FONT_HERSHEY_SIMPLEX, s.font, cv::Scalar(0, 0, 0), s.font_thickness,
                cv::LINE_AA);
  }
  return strip;
}

void draw_detections(cv::Mat& view, const Detections& rows, double sx, double sy,
                     const TargetSet& targets, int target, const Strokes& s) {
  for (int c = 0; c < static_cast<int>(rows.size()) && c < targets.size(); ++c) {
    const Detection& d = rows[c];
    if (!d.present) continue;
    const bool is_target = c == target;
    const cv::Scalar colour = is_target ? cv::Scalar(255, 40, 40) : cv::Scalar(255, 220, 0);
    const cv::Point a(int(d.box[0] * sx), int(d.box[1] * sy));
    const cv::Point b(int(d.box[2] * sx) - 1, int(d.box[3] * sy) - 1);
    cv::rectangle(view, a, b, colour, is_target ? s.line : s.thin, cv::LINE_AA);
    char label[64];
    std::snprintf(label, sizeof label, "%s %.2f", std::string(targets[c]).c_str(), d.confidence);
    const cv::Point text(a.x + 2, std::max(a.y - 3, s.text_height - 4));
    cv::putText(view, label, text, cv::FONT_HERSHEY_SIMPLEX, s.font * 0.8, cv::Scalar(0, 0, 0),
                s.font_thickness + 2, cv::LINE_AA);
    cv::putText(view, label, text, cv::FONT_HERSHEY_SIMPLEX, s.font * 0.8, colour, s.font_thickness,
                cv::LINE_AA);
  }
}

void paste(cv::Mat& canvas, const cv::Mat& rgb, int x, int y) {
  const cv::Rect r = cv::Rect(x, y, rgb.cols, rgb.rows) & cv::Rect(0, 0, canvas.cols, canvas.rows);
  if (r.empty()) return;
  rgb(cv::Rect(r.x - x, r.y - y, r.width, r.height)).copyTo(canvas(r));
}

}  // namespace figure

using namespace figure;

const char* seen_definition_name(SeenDefinition seen) {
  return seen == SeenDefinition::Detector ? "detector" : "ground truth";
}

int seen_step(const EpisodeRecord& r, SeenDefinition seen) {
  return seen == SeenDefinition::Detector ? r.seen_step_detector : r.seen_step_gt;
}

namespace {

Expected<AgentPose> parse_state_key(const World& world, const std::string& key,
                                    const std::string& where) {
  float x = 0, z = 0;
  int rotation = 0, horizon = 0;
  char tail;
  if (std::sscanf(key.c_str(), "%f|%f|%d|%d%c", &x, &z, &rotation, &horizon, &tail) != 4)
    return make_error(where, "pose \"" + key + "\" is not a state key x|z|rotation|horizon");
  const float grid = world.protocol.grid_size;
  AgentPose pose;
  pose.ix = int(std::lround(x / grid));
  pose.iz = int(std::lround(z / grid));
  pose.rotation = rotation;
  pose.horizon = horizon;
  const int state = world.graph.state_of(pose);
  if (state < 0)
    return make_error(where, "pose " + key + " is not a reachable state of scene " +
                                 world.scene->name + " (records made on another scene library?)");
  // The graph's pose carries the floor height under it (the camera stands on
  // it), which the key does not: a replay renders from exactly where the eval
  // run's camera was.
  return world.graph.pose(state);
}

double spl_of(const EpisodeRecord& r) {
  return r.success ? double(r.optimal) / std::max(r.length, r.optimal) : 0.0;
}

std::vector<std::string> caption_lines(const EpisodeRecord& r, SeenDefinition seen) {
  char line[512];
  std::snprintf(line, sizeof line, "episode %s  %s  target %s  %s", r.episode_id.c_str(),
                r.scene_id.c_str(), r.object_category.c_str(), r.success ? "SUCCESS" : "FAILURE");
  std::vector<std::string> lines{line};
  std::snprintf(line, sizeof line, "agent %s  L %d  L* %d  SPL %.3f  collisions %d",
                r.agent.c_str(), r.length, r.optimal, spl_of(r), r.collisions);
  lines.emplace_back(line);
  auto step_text = [](int step) { return step < 0 ? std::string("never") : std::to_string(step); };
  lines.push_back(std::string("first sight: detector ") + step_text(r.seen_step_detector) +
                  ", ground truth " + step_text(r.seen_step_gt) + "; phases split at the " +
                  seen_definition_name(seen) + "'s");
  return lines;
}

PathDrawing drawing_of(const EpisodePath& path, const EpisodeRecord& r, SeenDefinition seen) {
  PathDrawing d;
  d.path = &path;
  d.phase_step = seen_step(r, seen);
  d.seen_gt = r.seen_step_gt;
  d.seen_detector = r.seen_step_detector;
  d.success = r.success;
  return d;
}

// Map, then caption, then legend, each as wide as the widest.
TrajectoryFigure assemble(const cv::Mat& map_image, const BaseMap& map,
                          const std::vector<cv::Mat>& beside,
                          const std::vector<std::string>& caption, const FigureStyle& style,
                          bool compare) {
  const Strokes s = strokes_for(style.pixels_per_metre);
  const int pad = std::max(6, s.text_height / 2);
  int beside_width = 0, beside_height = 0;
  for (const cv::Mat& m : beside) {
    beside_width = std::max(beside_width, m.cols);
    beside_height += m.rows + pad;
  }
  int width = map_image.cols + (beside.empty() ? 0 : pad + beside_width) + 2 * pad;
  for (const std::string& line : caption) width = std::max(width, text_width(line, s) + 2 * pad);
  const cv::Mat legend = style.legend ? legend_strip(width, s, compare) : cv::Mat();
  const int top = std::max(map_image.rows, beside_height);
  const int height = pad + top + int(caption.size()) * s.text_height + pad + legend.rows;
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  paste(canvas, map_image, pad, pad);
  int y = pad;
  for (const cv::Mat& m : beside) {
    paste(canvas, m, pad + map_image.cols + pad, y);
    y += m.rows + pad;
  }
  draw_text_lines(canvas, {pad, pad + top}, caption, s);
  if (!legend.empty()) paste(canvas, legend, 0, pad + top + int(caption.size()) * s.text_height);
  TrajectoryFigure f;
  f.picture = to_picture(canvas);
  f.map.origin = map.origin;
  f.map.metres_per_pixel = map.metres_per_pixel;
  f.map_offset = {pad, pad};
  return f;
}

}  // namespace

Expected<EpisodePath> episode_path(const World& world, const EpisodeRecord& record,
                                   const std::string& where) {
  EpisodePath path;
  if (record.poses.empty())
    return make_error(where, "episode " + record.episode_id +
                                 " has no poses (a record written before datnav stored them)");
  if (record.poses.size() != record.actions.size() + 1)
    return make_error(where, "episode " + record.episode_id + " has " +
                                 std::to_string(record.poses.size()) + " poses for " +
                                 std::to_string(record.actions.size()) +
                                 " actions (expected one more pose than actions)");
  for (const std::string& key : record.poses) {
    auto pose = parse_state_key(world, key, where);
    if (!pose) return pose.error();
    path.poses.push_back(*pose);
  }
  for (std::size_t i = 0; i < record.actions.size(); ++i) {
    const auto action = parse_action(record.actions[i]);
    if (!action)
      return make_error(
          where, "unknown action \"" + record.actions[i] + "\" at step " + std::to_string(i + 1));
    const int from = world.graph.state_of(path.poses[i]);
    const int to = world.graph.state_of(path.poses[i + 1]);
    if (world.graph.next(from, *action) != to)
      return make_error(where, "step " + std::to_string(i + 1) + " (" + record.actions[i] +
                                   " from " + record.poses[i] + ") cannot reach " +
                                   record.poses[i + 1] + " in scene " + world.scene->name +
                                   " (records made on another scene library?)");
    if (*action == Action::MoveAhead && from == to) path.collision_steps.push_back(int(i) + 1);
    path.actions.push_back(*action);
  }
  path.goal = world.visibility.states_seeing(world.physics, world.graph, record.object_category);
  const std::vector<int> distance = distances_to_goal(world.graph, path.goal);
  const int start = world.graph.state_of(path.poses[0]);
  if (distance[start] < 0)
    return make_error(where, "target " + record.object_category + " of episode " +
                                 record.episode_id + " cannot be seen anywhere in scene " +
                                 world.scene->name + " (records made on another scene library?)");
  path.optimal = distance[start] + 1;
  if (path.optimal != record.optimal)
    return make_error(where, "episode " + record.episode_id + " says L* " +
                                 std::to_string(record.optimal) + " but scene " +
                                 world.scene->name + " gives " + std::to_string(path.optimal) +
                                 " from its start (records made on another scene library?)");
  return path;
}

int first_differing_step(const EpisodeRecord& a, const EpisodeRecord& b) {
  const std::size_t n = std::min(a.actions.size(), b.actions.size());
  for (std::size_t i = 0; i < n; ++i)
    if (a.actions[i] != b.actions[i]) return int(i) + 1;
  if (a.actions.size() != b.actions.size()) return int(n) + 1;
  return 0;
}

Expected<BaseMap> render_base_map(const World& world, float pixels_per_metre,
                                  const std::string& device) {
  RenderConfig config;
  config.set_image_size(16);
  config.egl.device = device;
  auto renderer = Renderer::create(*world.scene, config);
  if (!renderer) return renderer.error();
  TopDownConfig td;
  td.pixels_per_metre = pixels_per_metre;
  td.region = map_region(world);
  const TopDownMap top = renderer->render_top_down(td);
  BaseMap map;
  map.origin = top.origin;
  map.metres_per_pixel = top.metres_per_pixel;
  map.picture.width = top.frame.width;
  map.picture.height = top.frame.height;
  map.picture.rgb = top.frame.rgb;
  // Nothing drawn (outside the room): white, as on paper.
  for (std::size_t i = 0; i < top.frame.instance.size(); ++i) {
    if (top.frame.instance[i] != kInstanceBackground) continue;
    map.picture.rgb[3 * i] = map.picture.rgb[3 * i + 1] = map.picture.rgb[3 * i + 2] = 255;
  }
  return map;
}

Expected<TrajectoryFigure> draw_trajectory(const World& world, const BaseMap& map,
                                           const EpisodeRecord& record, const FigureStyle& style,
                                           const std::string& where,
                                           const std::vector<Picture>& beside) {
  auto path = episode_path(world, record, where);
  if (!path) return path.error();
  const Strokes s = strokes_for(1.0f / map.metres_per_pixel);
  cv::Mat image = to_mat(map.picture);
  const MapPlacement at{&map, {0, 0}};
  draw_scene_marks(image, at, world, record.object_category, path->goal, s);
  draw_path(image, at, world, drawing_of(*path, record, style.seen), s);
  std::vector<cv::Mat> panels;
  panels.reserve(beside.size());
  for (const Picture& p : beside) panels.push_back(to_mat(p));
  return assemble(image, map, panels, caption_lines(record, style.seen), style, false);
}

Expected<std::vector<Picture>> detector_views(const World& world, const std::string& scene_path,
                                              const EpisodeRecord& record,
                                              const std::string& detector, int render_size,
                                              const FigureStyle& style, const std::string& where) {
  auto spec = parse_detector_spec(detector);
  if (!spec) return spec.error();
  auto path = episode_path(world, record, where);
  if (!path) return path.error();
  EnvironmentConfig config;
  config.render_config.set_image_size(render_size);
  config.render_config.egl.device = style.device;
  config.detector.seed = record.seed;
  apply_detector_spec(*spec, config);
  auto env = open_live_environment(scene_path, WorldOptions{}, config);
  if (!env) return env.error();
  const TargetSet& targets = world.scene->targets();
  const auto target = targets.index(record.object_category);
  if (!target)
    return make_error(where,
                      record.object_category + " is not a target of " + std::string(targets.name));
  const int target_row = *target;
  const Strokes label = strokes_for(100.0f);
  std::vector<Picture> views;
  auto add_view = [&](const Observation& obs, const std::string& text) {
    cv::Mat rgb(obs.height, obs.width, CV_8UC3, const_cast<std::uint8_t*>(obs.rgb->data()));
    cv::Mat view;
    cv::resize(rgb, view, cv::Size(style.view_size, style.view_size), 0, 0, cv::INTER_LINEAR);
    draw_detections(view, obs.detections, double(style.view_size) / obs.width,
                    double(style.view_size) / obs.height, targets, target_row, label);
    cv::Mat panel(view.rows + label.text_height, std::max(view.cols, text_width(text, label)),
                  CV_8UC3, cv::Scalar(255, 255, 255));
    paste(panel, view, 0, label.text_height);
    draw_text_lines(panel, {0, 0}, {text}, label);
    views.push_back(to_picture(panel));
  };
  // Replayed as datnav eval ran it: the same start, actions and frame key.
  const Observation* obs =
      &(*env)->reset(path->poses[0], *target, episode_frame_key(record.seed, record.episode_id));
  const std::string name = spec->text();
  bool seen = (*env)->truth().detector_sees;
  if (seen) add_view(*obs, "first sight (" + name + "): start");
  const int steps = static_cast<int>(path->actions.size());
  for (int step = 0; step < steps; ++step) {
    obs = &(*env)->step(path->actions[step]);
    if (!seen && (*env)->truth().detector_sees) {
      seen = true;
      add_view(*obs, "first sight (" + name + "): step " + std::to_string(step + 1));
    }
  }
  if (!seen) views.clear();
  add_view(*obs, std::string(seen ? "" : "never seen by " + name + "; ") + "after step " +
                     std::to_string(steps) + (record.success ? " (success)" : " (failure)"));
  return views;
}

Expected<TrajectoryFigure> draw_comparison(const World& world, const BaseMap& map,
                                           const EpisodeRecord& a, const EpisodeRecord& b,
                                           const FigureStyle& style, const std::string& where_a,
                                           const std::string& where_b) {
  if (a.episode_id != b.episode_id)
    return make_error(where_b, "episode " + b.episode_id + " is not episode " + a.episode_id);
  auto path_a = episode_path(world, a, where_a);
  if (!path_a) return path_a.error();
  auto path_b = episode_path(world, b, where_b);
  if (!path_b) return path_b.error();
  if (!(path_a->poses[0] == path_b->poses[0]))
    return make_error(where_b, "episode " + b.episode_id + " starts at " + b.poses[0] +
                                   ", not at " + a.poses[0] + " as in " + where_a);
  const Strokes s = strokes_for(1.0f / map.metres_per_pixel);
  cv::Mat image = to_mat(map.picture);
  const MapPlacement at{&map, {0, 0}};
  draw_scene_marks(image, at, world, a.object_category, path_a->goal, s);
  draw_path(image, at, world, drawing_of(*path_a, a, style.seen), s);
  PathDrawing other = drawing_of(*path_b, b, style.seen);
  other.search = kOtherSearchColour;
  other.navigate = kOtherNavigateColour;
  other.offset_m = Eigen::Vector2f(0.05f, 0.05f);
  draw_path(image, at, world, other, s);

  const int k = first_differing_step(a, b);
  std::vector<cv::Mat> beside;
  std::vector<std::string> caption = caption_lines(a, style.seen);
  caption[0] = "A: " + caption[0];
  caption[1] = "A: " + caption[1];
  char line_b[256];
  std::snprintf(line_b, sizeof line_b, "B: agent %s  %s  L %d  SPL %.3f  collisions %d",
                b.agent.c_str(), b.success ? "SUCCESS" : "FAILURE", b.length, spl_of(b),
                b.collisions);
  caption.insert(caption.begin() + 2, line_b);
  if (k == 0) {
    caption.push_back("the two agents took the same actions");
  } else {
    const ProtocolConfig& c = world.protocol;
    const AgentPose& parting = path_a->poses[k - 1];
    cv::circle(image, rounded(at.pixel(parting.x(c), parting.z(c))), int(s.marker * 1.6),
               cv::Scalar(0, 0, 0), s.line, cv::LINE_AA);
    // The label right of the ring, or left of it where the map ends.
    const std::string label_text = "step " + std::to_string(k);
    const cv::Point centre = rounded(at.pixel(parting.x(c), parting.z(c)));
    cv::Point label_at = centre + cv::Point(int(s.marker * 1.8), -int(s.marker * 1.2));
    if (label_at.x + text_width(label_text, s) + 4 > image.cols)
      label_at.x = centre.x - int(s.marker * 1.8) - text_width(label_text, s);
    cv::putText(image, label_text, label_at, cv::FONT_HERSHEY_SIMPLEX, s.font, cv::Scalar(0, 0, 0),
                s.font_thickness + 1, cv::LINE_AA);
    auto action_at = [k](const EpisodeRecord& r) {
      return k <= int(r.actions.size()) ? r.actions[k - 1] : std::string("(ended)");
    };
    caption.push_back("first differing step " + std::to_string(k) + ": A " + action_at(a) + ", B " +
                      action_at(b) + "; frames: each agent's view after it");
    RenderConfig config;
    config.set_image_size(style.view_size);
    config.egl.device = style.device;
    auto renderer = Renderer::create(*world.scene, config);
    if (!renderer) return renderer.error();
    const Strokes label = strokes_for(100.0f);
    for (const auto& [path, record, name] :
         {std::tuple{&*path_a, &a, "A"}, std::tuple{&*path_b, &b, "B"}}) {
      const int step = std::min<int>(k, int(path->actions.size()));
      const Frame& frame = renderer->render(path->poses[step], world.protocol, kSensorRgb);
      cv::Mat view(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
      const std::string text = std::string(name) + " after step " + std::to_string(step) + ": " +
                               (step > 0 ? record->actions[step - 1] : std::string("start"));
      cv::Mat panel(view.rows + label.text_height, std::max(view.cols, text_width(text, label)),
                    CV_8UC3, cv::Scalar(255, 255, 255));
      paste(panel, view, 0, label.text_height);
      draw_text_lines(panel, {0, 0}, {text}, label);
      beside.push_back(panel.clone());
    }
  }
  return assemble(image, map, beside, caption, style, true);
}

Expected<EpisodePick> parse_episode_pick(const std::string& text) {
  if (text == "failures") return EpisodePick::Failures;
  if (text == "successes") return EpisodePick::Successes;
  if (text == "longest") return EpisodePick::Longest;
  if (text == "random") return EpisodePick::Random;
  return make_error("--pick \"" + text + "\"", "expected failures, successes, longest or random");
}

std::vector<const EpisodeRecord*> pick_episodes(const std::vector<EpisodeRecord>& records,
                                                EpisodePick pick, int count, std::uint64_t seed) {
  std::vector<const EpisodeRecord*> chosen;
  for (const EpisodeRecord& r : records) {
    if (pick == EpisodePick::Failures && r.success) continue;
    if (pick == EpisodePick::Successes && !r.success) continue;
    chosen.push_back(&r);
  }
  auto by_id = [](const EpisodeRecord* x, const EpisodeRecord* y) {
    return x->episode_id < y->episode_id;
  };
  if (pick == EpisodePick::Longest) {
    std::sort(chosen.begin(), chosen.end(), [&](const EpisodeRecord* x, const EpisodeRecord* y) {
      return x->length != y->length ? x->length > y->length : by_id(x, y);
    });
  } else if (pick == EpisodePick::Random) {
    std::sort(chosen.begin(), chosen.end(), [&](const EpisodeRecord* x, const EpisodeRecord* y) {
      const std::uint64_t kx = keyed_random(seed, x->episode_id, 0);
      const std::uint64_t ky = keyed_random(seed, y->episode_id, 0);
      return kx != ky ? kx < ky : by_id(x, y);
    });
  } else {
    std::sort(chosen.begin(), chosen.end(), by_id);
  }
  if (int(chosen.size()) > count) chosen.resize(std::max(0, count));
  return chosen;
}

Picture contact_sheet(const std::vector<Picture>& tiles, int columns, bool legend,
                      float pixels_per_metre) {
  const Strokes s = strokes_for(pixels_per_metre);
  const int n = int(tiles.size());
  if (columns <= 0) columns = std::max(1, int(std::ceil(std::sqrt(double(std::max(n, 1))))));
  const int rows = (n + columns - 1) / columns;
  int cell_w = 1, cell_h = 1;
  for (const Picture& t : tiles) {
    cell_w = std::max(cell_w, t.width);
    cell_h = std::max(cell_h, t.height);
  }
  const int gap = std::max(6, s.text_height / 2);
  const int width = columns * cell_w + (columns + 1) * gap;
  const cv::Mat strip = legend ? legend_strip(width, s, false) : cv::Mat();
  cv::Mat sheet(rows * cell_h + (rows + 1) * gap + strip.rows, width, CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (int i = 0; i < n; ++i) {
    const int x = gap + (i % columns) * (cell_w + gap);
    const int y = gap + (i / columns) * (cell_h + gap);
    paste(sheet, to_mat(tiles[i]), x, y);
    cv::rectangle(sheet, {x - 1, y - 1}, {x + tiles[i].width, y + tiles[i].height},
                  cv::Scalar(200, 200, 200), 1);
  }
  if (!strip.empty()) paste(sheet, strip, 0, rows * cell_h + (rows + 1) * gap);
  return to_picture(sheet);
}

Expected<bool> write_picture_png(const std::string& path, const Picture& picture) {
  if (std::filesystem::path(path).extension() != ".png")
    return make_error(path, "the picture is written as PNG: name the file *.png");
  cv::Mat bgr;
  cv::cvtColor(to_mat(picture), bgr, cv::COLOR_RGB2BGR);
  std::vector<unsigned char> bytes;
  const auto encoded = encode_image(image_view(bgr), ".png", bytes);
  if (!encoded) return make_error(path, "cannot encode PNG: " + encoded.error().message);
  if (!*encoded) return make_error(path, "cannot encode PNG");
  return write_file_atomic(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace datnav
