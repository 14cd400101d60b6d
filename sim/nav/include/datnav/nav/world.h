// A loaded scene with its physics world, navigation graph and visibility
// oracle: what the CLI, episode generator and environments start from.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/assets/scene_loader.h"
#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"
#include "datnav/nav/nav_graph.h"
#include "datnav/nav/physics.h"
#include "datnav/nav/visibility.h"

namespace datnav {

struct WorldOptions {
  SceneLoadOptions load;
  ProtocolConfig protocol;
  PhysicsConfig physics;
  VisibilityConfig visibility;
  // Flood-fill start (x, z in m); default: the scene's agent_start, else the
  // largest navigable region.
  std::optional<Eigen::Vector2f> start;
};

struct World {
  std::unique_ptr<const Scene> scene;  // stable address: the oracle points to it
  ProtocolConfig protocol;
  PhysicsWorld physics;
  NavGraph graph;
  VisibilityOracle visibility;
};

// Loads `path` (scene folder, scene.json or bare mesh) and builds the rest.
// Every error message names the scene file.
Expected<std::unique_ptr<World>> open_world(const std::string& path,
                                            const WorldOptions& options = {});
// The same for a scene built in code.
Expected<std::unique_ptr<World>> make_world(Scene scene, const WorldOptions& options = {});

// Opens each scene's World once while something holds it: open() of a path
// already open returns that same World, so N environments on one scene hold
// one model (a World nothing holds any more is freed, and opened again when
// asked for). Every World gets the options given here. Thread-safe; two
// threads opening different paths load at once.
class WorldShare {
 public:
  explicit WorldShare(WorldOptions options = {});
  WorldShare(const WorldShare&) = delete;
  WorldShare& operator=(const WorldShare&) = delete;
  ~WorldShare();

  Expected<std::shared_ptr<const World>> open(const std::string& path);
  // Worlds open now (held by someone).
  int open_count() const;
  // Paths it keeps an entry for: those open or loading, and those freed or
  // failed since the last open() (each open() drops the others), so a
  // long-lived process opening many scenes in turn keeps a bounded map.
  std::size_t tracked_paths() const;

 private:
  struct Entry;
  WorldOptions options_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Entry>> entries_;
};

struct CategorySummary {
  std::string category;
  bool is_target = false;
  int instances = 0;
  int states_seeing = 0;  // reachable states from which an instance is visible
};

struct SceneSummary {
  std::string name;
  std::string source;
  std::string room_type;   // "" for bare meshes
  std::string target_set;  // name of the scene's target set (categories.h)
  int target_count = 0;    // categories in that set
  std::size_t triangles = 0;
  Eigen::AlignedBox3f bounds;
  int objects = 0;
  int positions = 0;
  int states = 0;
  std::vector<CategorySummary> categories;   // sorted by name
  std::vector<std::string> missing_targets;  // targets of the room type absent from the scene
};

SceneSummary summarize(const World& world);

// What a top-down map of `world` should frame, world (x, z), m: every
// reachable grid position widened by the body's radius, and every object's
// footprint. Geometry beyond them (a window's outdoor backdrop, terrain around
// a building) is left out. Empty when the scene has neither.
Eigen::AlignedBox2f map_region(const World& world);

// Parses "x,z,rotation,horizon" (m, m, deg, deg) into a pose on `world`'s grid.
// Fails when malformed, off the grid, off the protocol's angles or unreachable.
Expected<AgentPose> parse_pose(const World& world, const std::string& text);

// Shortest path from `start` to a state where `category` is visible.
Expected<PathResult> path_to_category(const World& world, const AgentPose& start,
                                      const std::string& category);

}  // namespace datnav
