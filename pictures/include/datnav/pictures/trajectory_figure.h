// Pictures of episodes drawn from result records (runner.h) on a scene's
// top-down map: the trajectory figure, the two-agent comparison and the
// contact sheet of `datnav show`. Line widths, markers and fonts scale with the
// map's resolution (pixels per metre); the same inputs give the same pixels.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/eval/runner.h"
#include "datnav/nav/motion.h"
#include "datnav/nav/world.h"

namespace datnav {

// An 8-bit RGB picture, rows top to bottom.
struct Picture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3

  std::array<std::uint8_t, 3> at(int x, int y) const {
    const std::size_t i = (std::size_t(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

using Colour = std::array<std::uint8_t, 3>;  // RGB
// Path colours: steps before the first sight (search), after it (navigate);
// the second agent of a comparison gets its own pair.
inline constexpr Colour kSearchColour{31, 119, 180};        // blue
inline constexpr Colour kNavigateColour{255, 127, 14};      // orange
inline constexpr Colour kOtherSearchColour{148, 103, 189};  // purple
inline constexpr Colour kOtherNavigateColour{44, 160, 44};  // green
inline constexpr Colour kTargetColour{214, 39, 40};         // target instances, outlined
inline constexpr Colour kGoalColour{120, 220, 120};         // goal positions, shaded (blended)
inline constexpr Colour kCollisionColour{200, 0, 0};

// Which first sight ends the search phase (docs/design.md: the detector's by default).
enum class SeenDefinition { Detector, GroundTruth };
const char* seen_definition_name(SeenDefinition seen);  // "detector" | "ground truth"

struct FigureStyle {
  float pixels_per_metre = 100;  // map resolution; strokes and text scale with it
  SeenDefinition seen = SeenDefinition::Detector;
  bool legend = true;           // off for contact-sheet tiles (the sheet has one)
  int view_size = 240;          // comparison: side of each first-person frame, pixels
  std::string device = "auto";  // EGL device (renderer.h) of the map and the frames
};

// A record's poses and actions read on a world and checked against it.
struct EpisodePath {
  std::vector<AgentPose> poses;      // the start, then after each action (L + 1)
  std::vector<Action> actions;       // L
  std::vector<int> collision_steps;  // steps (1 = first action) whose MoveAhead was blocked
  std::vector<std::uint8_t> goal;    // per grid state: 1 where the target is visible
  int optimal = 0;                   // L* on this world (Done included)
};

// Fails naming `where` when the record does not belong to `world`: a pose that
// is not a reachable state, an action that does not lead from one recorded
// pose to the next, a target absent from the scene, or an L* that differs
// from the world's (records made on another scene library).
Expected<EpisodePath> episode_path(const World& world, const EpisodeRecord& record,
                                   const std::string& where);

// Step (1 = the first action) of the first action in which two records of one
// episode differ; 0 when the action lists are equal, min(L_a, L_b) + 1 when
// one list is a prefix of the other.
int first_differing_step(const EpisodeRecord& a, const EpisodeRecord& b);

// The step at which the search phase ends under `seen` (-1: never seen).
int seen_step(const EpisodeRecord& record, SeenDefinition seen);

// The top-down render a figure draws on (rendered once per scene and map
// resolution): grey walls and furniture seen from above, north (-z) up.
struct BaseMap {
  Picture picture;
  Eigen::Vector2f origin{0, 0};  // world (x, z) in m of the top-left pixel corner
  float metres_per_pixel = 0.01f;
  // Pixel coordinates (x right, y down) of world (x, z) in m.
  Eigen::Vector2f pixel_of(float x, float z) const {
    return {(x - origin.x()) / metres_per_pixel, (z - origin.y()) / metres_per_pixel};
  }
};
Expected<BaseMap> render_base_map(const World& world, float pixels_per_metre,
                                  const std::string& device = "auto");

struct TrajectoryFigure {
  Picture picture;
  BaseMap map;                       // the map's geometry (its picture is not kept)
  Eigen::Vector2i map_offset{0, 0};  // pixel of the map's top-left corner in `picture`
  // Picture pixel of world (x, z) in m.
  Eigen::Vector2f pixel_of(float x, float z) const {
    return map.pixel_of(x, z) + map_offset.cast<float>();
  }
};

// One episode: the path as an arrow per MoveAhead, coloured by phase (search
// before the first sight under style.seen, navigate after), the start pose,
// the target instances outlined, the goal positions shaded, the first sight
// under both definitions, collisions, the final pose, a legend and a caption
// (episode, target, success, L, L*, SPL). `where` names the record in errors.
// `beside`: pictures placed right of the map (detector_views()).
Expected<TrajectoryFigure> draw_trajectory(const World& world, const BaseMap& map,
                                           const EpisodeRecord& record, const FigureStyle& style,
                                           const std::string& where,
                                           const std::vector<Picture>& beside = {});

// What a detector saw in a record's episode (`show --detector`): the episode
// replayed live in the scene at `scene_path` (whose world is `world`) as
// datnav eval ran it (the same start, actions and frame keys), rendered at
// `render_size` pixels with `detector` (DetectorSpec text) drawing its rows;
// the first-person views, style.view_size wide and labelled, at that
// detector's first sight of the target and after the last action.
Expected<std::vector<Picture>> detector_views(const World& world, const std::string& scene_path,
                                              const EpisodeRecord& record,
                                              const std::string& detector, int render_size,
                                              const FigureStyle& style, const std::string& where);

// Two agents on one episode on one map, the second path drawn slightly offset
// in its own colours, the first differing step marked, and beside the map the
// first-person frames of both agents after that step.
Expected<TrajectoryFigure> draw_comparison(const World& world, const BaseMap& map,
                                           const EpisodeRecord& a, const EpisodeRecord& b,
                                           const FigureStyle& style, const std::string& where_a,
                                           const std::string& where_b);

// Which records a contact sheet shows. Ties and the random order depend only
// on episode ids and `seed`, never on the order of the file.
enum class EpisodePick { Failures, Successes, Longest, Random };
Expected<EpisodePick> parse_episode_pick(const std::string& text);
std::vector<const EpisodeRecord*> pick_episodes(const std::vector<EpisodeRecord>& records,
                                                EpisodePick pick, int count,
                                                std::uint64_t seed = 0);

// Tiles in rows of `columns` (0: about square), each cell as large as the
// largest tile, white gaps; a legend strip under them when `legend`.
Picture contact_sheet(const std::vector<Picture>& tiles, int columns, bool legend,
                      float pixels_per_metre);

// PNG written atomically (file_io.h): a failed write leaves no file.
Expected<bool> write_picture_png(const std::string& path, const Picture& picture);

}  // namespace datnav
