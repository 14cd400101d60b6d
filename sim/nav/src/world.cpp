#include "datnav/nav/world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "datnav/base/categories.h"

namespace datnav {
namespace {

Error name_scene(const Scene& scene, const Error& error) {
  if (error.message.rfind(scene.source, 0) == 0) return error;
  return make_error(scene.source.empty() ? scene.name : scene.source, error.message);
}

}  // namespace

struct WorldShare::Entry {
  std::mutex mutex;  // held while this path loads
  std::weak_ptr<const World> world;
};

WorldShare::WorldShare(WorldOptions options) : options_(std::move(options)) {}
WorldShare::~WorldShare() = default;

Expected<std::shared_ptr<const World>> WorldShare::open(const std::string& path) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // Entries of freed Worlds go: nobody holds them (copies are only taken
    // under mutex_), so none is loading either.
    for (auto it = entries_.begin(); it != entries_.end();) {
      if (it->first != path && it->second.use_count() == 1 && it->second->world.expired())
        it = entries_.erase(it);
      else
        ++it;
    }
    auto& slot = entries_[path];
    if (!slot) slot = std::make_shared<Entry>();
    entry = slot;
  }
  std::lock_guard<std::mutex> lock(entry->mutex);
  if (auto world = entry->world.lock()) return world;
  auto opened = open_world(path, options_);
  if (!opened) return opened.error();
  std::shared_ptr<const World> world = std::move(opened).value();
  entry->world = world;
  return world;
}

std::size_t WorldShare::tracked_paths() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

int WorldShare::open_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  int n = 0;
  for (const auto& [path, entry] : entries_) {
    std::lock_guard<std::mutex> hold(entry->mutex);
    n += entry->world.expired() ? 0 : 1;
  }
  return n;
}

Expected<std::unique_ptr<World>> make_world(Scene scene, const WorldOptions& options) {
  if (const std::string problem = options.protocol.validate(); !problem.empty()) {
    return make_error("protocol config", problem);
  }
  const auto start = options.start ? options.start : scene.agent_start;
  auto physics = PhysicsWorld::build(scene, options.protocol.body, options.physics);
  if (!physics) return name_scene(scene, physics.error());
  auto graph = NavGraph::build(*physics, options.protocol, start);
  if (!graph) return name_scene(scene, graph.error());
  if (scene.from_bare_mesh) {
    // docs/design.md: the floor is y = 0 after loading. A bare mesh's floor is
    // whatever its authors modelled (simple_room.glb's is 0.145 m above z = 0):
    // move the mesh down by the median floor height of the navigable region.
    std::vector<float> heights;
    heights.reserve(graph->position_count());
    for (int p = 0; p < graph->position_count(); ++p) heights.push_back(graph->position(p).floor_y);
    std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
    const float floor = heights[heights.size() / 2];
    if (std::abs(floor) > 1e-5f) {
      for (auto& piece : scene.architecture)
        piece.transform = Eigen::Translation3f(0, -floor, 0) * piece.transform;
      for (auto& object : scene.objects)
        object.transform = Eigen::Translation3f(0, -floor, 0) * object.transform;
      scene.compute_bounds();
      physics = PhysicsWorld::build(scene, options.protocol.body, options.physics);
      if (!physics) return name_scene(scene, physics.error());
      graph = NavGraph::build(*physics, options.protocol, start);
      if (!graph) return name_scene(scene, graph.error());
    }
  }
  auto owned = std::make_unique<const Scene>(std::move(scene));
  VisibilityOracle oracle(*owned, options.protocol, options.visibility);
  auto world = std::unique_ptr<World>(new World{std::move(owned), options.protocol,
                                                std::move(physics).value(),
                                                std::move(graph).value(), std::move(oracle)});
  return world;
}

Expected<std::unique_ptr<World>> open_world(const std::string& path, const WorldOptions& options) {
  auto scene = load_scene(path, options.load);
  if (!scene) return scene.error();
  return make_world(std::move(scene).value(), options);
}

Eigen::AlignedBox2f map_region(const World& world) {
  Eigen::AlignedBox2f box;
  const float grid = world.protocol.grid_size, radius = world.protocol.body.radius;
  for (int p = 0; p < world.graph.position_count(); ++p) {
    const GridPosition& g = world.graph.position(p);
    const Eigen::Vector2f centre(g.ix * grid, g.iz * grid);
    box.extend(centre - Eigen::Vector2f::Constant(radius));
    box.extend(centre + Eigen::Vector2f::Constant(radius));
  }
  for (const SceneObject& o : world.scene->objects) {
    if (o.world_bounds.isEmpty()) continue;
    box.extend(Eigen::Vector2f(o.world_bounds.min().x(), o.world_bounds.min().z()));
    box.extend(Eigen::Vector2f(o.world_bounds.max().x(), o.world_bounds.max().z()));
  }
  return box;
}

SceneSummary summarize(const World& world) {
  const Scene& scene = *world.scene;
  SceneSummary s;
  s.name = scene.name;
  s.source = scene.source;
  s.room_type = scene.room_type.value_or("");
  s.target_set = std::string(scene.targets().name);
  s.target_count = scene.targets().size();
  s.triangles = scene.triangle_count();
  s.bounds = scene.bounds;
  s.objects = static_cast<int>(scene.objects.size());
  s.positions = world.graph.position_count();
  s.states = world.graph.state_count();
  std::map<std::string, int> counts;
  for (const auto& o : scene.objects) ++counts[o.category];
  for (const auto& [category, n] : counts) {
    CategorySummary c;
    c.category = category;
    c.instances = n;
    c.is_target = scene.targets().contains(category);
    const auto goal = world.visibility.states_seeing(world.physics, world.graph, category);
    c.states_seeing = static_cast<int>(std::count(goal.begin(), goal.end(), 1));
    s.categories.push_back(c);
  }
  if (scene.room_type) {
    // A single room's targets, or an apartment's (its whole target set).
    for (auto target : targets_of_room_type(*scene.room_type)) {
      if (!counts.count(std::string(target))) s.missing_targets.emplace_back(target);
    }
  }
  return s;
}

Expected<AgentPose> parse_pose(const World& world, const std::string& text) {
  const ProtocolConfig& c = world.protocol;
  double x, z, rotation, horizon;
  char tail;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf,%lf%c", &x, &z, &rotation, &horizon, &tail) != 4 ||
      !std::isfinite(x) || !std::isfinite(z)) {
    return make_error("pose \"" + text + "\"",
                      "expected x,z,rotation,horizon (m, m, degrees, degrees)");
  }
  AgentPose pose;
  pose.ix = static_cast<int>(std::lround(x / c.grid_size));
  pose.iz = static_cast<int>(std::lround(z / c.grid_size));
  if (std::abs(pose.ix * c.grid_size - x) > 1e-3 || std::abs(pose.iz * c.grid_size - z) > 1e-3) {
    return make_error("pose \"" + text + "\"",
                      "x and z must lie on the " + std::to_string(c.grid_size) + " m grid");
  }
  pose.rotation = static_cast<int>(std::lround(rotation));
  pose.horizon = static_cast<int>(std::lround(horizon));
  pose.rotation = ((pose.rotation % 360) + 360) % 360;
  if (std::abs(rotation - std::lround(rotation)) > 1e-6 || pose.rotation % c.rotate_step_deg != 0) {
    return make_error("pose \"" + text + "\"",
                      "rotation must be a multiple of " + std::to_string(c.rotate_step_deg));
  }
  if (pose.horizon < c.horizon_min_deg || pose.horizon > c.horizon_max_deg ||
      (pose.horizon - c.horizon_min_deg) % c.look_step_deg != 0) {
    return make_error("pose \"" + text + "\"",
                      "horizon must be one of " + std::to_string(c.horizon_min_deg) + ".." +
                          std::to_string(c.horizon_max_deg) + " in steps of " +
                          std::to_string(c.look_step_deg));
  }
  const int p = world.graph.position_index(pose.ix, pose.iz);
  if (p < 0) {
    return make_error(world.scene->source,
                      "pose \"" + text +
                          "\" is not a reachable grid position (inside an obstacle, "
                          "off the floor, or outside the navigable region)");
  }
  pose.floor_y = world.graph.position(p).floor_y;
  return pose;
}

Expected<PathResult> path_to_category(const World& world, const AgentPose& start,
                                      const std::string& category) {
  if (!is_known_category(category)) {
    const std::string hint = suggest_category(category);
    return make_error(
        "category \"" + category + "\"",
        "unknown" + (hint.empty() ? std::string() : " (did you mean \"" + hint + "\"?)"));
  }
  const Scene& scene = *world.scene;
  if (std::none_of(scene.objects.begin(), scene.objects.end(),
                   [&](const SceneObject& o) { return o.category == category; })) {
    return make_error(scene.source, "has no object of category \"" + category + "\"");
  }
  const int state = world.graph.state_of(start);
  if (state < 0) return make_error(scene.source, "the start pose is not a reachable state");
  const auto goal = world.visibility.states_seeing(world.physics, world.graph, category);
  PathResult path = shortest_path(world.graph, state, goal);
  if (!path.found) {
    return make_error(scene.source,
                      "no reachable state sees a \"" + category + "\" from this start");
  }
  return path;
}

}  // namespace datnav
