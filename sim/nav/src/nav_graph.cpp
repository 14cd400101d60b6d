#include "datnav/nav/nav_graph.h"
#include "datnav/nav/shortest_paths.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <queue>
#include <set>
#include <tuple>

namespace datnav {
namespace {

constexpr int kHeadings = 8;  // MoveAhead directions, every 45 degrees

struct Region {
  std::vector<GridPosition> cells;
  std::map<std::pair<int, int>, int> index;       // (ix, iz) -> cell
  std::vector<std::array<int, kHeadings>> moves;  // cell -> neighbour cell per heading, -1 blocked
};

// Breadth-first flood fill with the agent's own MoveAhead test.
Region flood_fill(const PhysicsWorld& world, const ProtocolConfig& config,
                  const GridPosition& seed) {
  Region region;
  region.cells.push_back(seed);
  region.index[{seed.ix, seed.iz}] = 0;
  for (std::size_t head = 0; head < region.cells.size(); ++head) {
    std::array<int, kHeadings> targets;
    targets.fill(-1);
    for (int h = 0; h < kHeadings; ++h) {
      AgentPose pose;
      pose.ix = region.cells[head].ix;
      pose.iz = region.cells[head].iz;
      pose.floor_y = region.cells[head].floor_y;
      pose.rotation = h * 45;
      const auto next = try_move_ahead(world, config, pose);
      if (!next) continue;
      const auto key = std::make_pair(next->ix, next->iz);
      auto it = region.index.find(key);
      if (it == region.index.end()) {
        it = region.index.emplace(key, static_cast<int>(region.cells.size())).first;
        region.cells.push_back({next->ix, next->iz, next->floor_y});
      }
      targets[h] = it->second;
    }
    region.moves.push_back(targets);
  }
  return region;
}

// Floor heights where the capsule fits among a column's ray hits (sorted by
// fraction, top down), lowest first.
std::vector<float> standing_heights(const PhysicsWorld& world, const ProtocolConfig& config,
                                    const std::vector<RayHit>& column) {
  std::vector<float> heights;
  const float min_up = std::cos(config.max_floor_slope_deg * float(M_PI) / 180.0f);
  for (const RayHit& hit : column) {
    if (hit.normal.y() < min_up) continue;  // walls and undersides (ceilings, slabs) are not floor
    if (!heights.empty() && std::abs(heights.back() - hit.point.y()) < 1e-3f) continue;
    if (world.capsule_fits(hit.point)) heights.push_back(hit.point.y());
  }
  std::sort(heights.begin(), heights.end());
  return heights;
}

// A grid cell's column: every ray hit from `top` down to `bottom`, and the
// floor heights where the capsule fits, lowest first.
struct Column {
  std::vector<RayHit> hits;
  std::vector<float> heights;
};

Column cast_column(const PhysicsWorld& world, const ProtocolConfig& config, int ix, int iz,
                   float top, float bottom) {
  const float g = config.grid_size;
  Column column;
  column.hits = world.ray_cast_all({ix * g, top, iz * g}, {ix * g, bottom, iz * g});
  column.heights = standing_heights(world, config, column.hits);
  return column;
}

// Columns cast once in one survey: survey_regions() casts every column of the
// bounds, and survey_floor() looks for starts in the same ones.
struct Columns {
  const PhysicsWorld& world;
  const ProtocolConfig& config;
  float top, bottom;
  std::map<std::pair<int, int>, Column> cast;
  const Column& at(int ix, int iz) {
    auto it = cast.find({ix, iz});
    if (it == cast.end())
      it = cast.emplace(std::make_pair(ix, iz), cast_column(world, config, ix, iz, top, bottom))
               .first;
    return it->second;
  }
};

// The floor height NavGraph::build(start) stands on at a cell with this
// column: the lowest upward surface of the column, when the capsule fits there
// (a start under a table is refused, not put on the table top); nullopt otherwise.
std::optional<float> start_height(const ProtocolConfig& config, const Column& column) {
  const float min_up = std::cos(config.max_floor_slope_deg * float(M_PI) / 180.0f);
  float lowest = std::numeric_limits<float>::infinity();
  for (const RayHit& hit : column.hits) {
    if (hit.normal.y() >= min_up) lowest = std::min(lowest, hit.point.y());
  }
  if (column.heights.empty() || std::abs(column.heights.front() - lowest) > 1e-3f)
    return std::nullopt;
  return column.heights.front();
}

// Every region of the scene, flood-filled from every (cell, floor height)
// where the capsule stands, with what survey_floor() reports of each and the
// order of preference.
struct Survey {
  std::vector<Region> regions;
  std::vector<FloorRegion> info;
  std::vector<std::size_t> order;
};

Survey survey_regions(const PhysicsWorld& world, const ProtocolConfig& config, Columns& columns) {
  Survey survey;
  const Eigen::AlignedBox3f bounds = world.bounds();
  const float g = config.grid_size;
  // Regions are claimed per level, so a roof over the room does not hide the room.
  std::map<std::pair<int, int>, std::vector<float>> claimed;
  auto is_claimed = [&](int ix, int iz, float y) {
    const auto it = claimed.find({ix, iz});
    if (it == claimed.end()) return false;
    return std::any_of(it->second.begin(), it->second.end(),
                       [&](float h) { return std::abs(h - y) <= config.body.step_height; });
  };
  std::vector<Region>& regions = survey.regions;
  const int x0 = static_cast<int>(std::ceil(bounds.min().x() / g));
  const int x1 = static_cast<int>(std::floor(bounds.max().x() / g));
  const int z0 = static_cast<int>(std::ceil(bounds.min().z() / g));
  const int z1 = static_cast<int>(std::floor(bounds.max().z() / g));
  for (int ix = x0; ix <= x1; ++ix) {
    for (int iz = z0; iz <= z1; ++iz) {
      for (float y : columns.at(ix, iz).heights) {
        if (is_claimed(ix, iz, y)) continue;
        regions.push_back(flood_fill(world, config, {ix, iz, y}));
        for (const auto& cell : regions.back().cells)
          claimed[{cell.ix, cell.iz}].push_back(cell.floor_y);
      }
    }
  }
  // A region lying mostly over another one is an upper level (a roof, the
  // top of a wardrobe or ceiling slab).
  auto is_upper = [&](const Region& r) {
    std::size_t over = 0;
    for (const auto& cell : r.cells) {
      const auto& heights = claimed[{cell.ix, cell.iz}];
      over += std::any_of(heights.begin(), heights.end(),
                          [&](float h) { return h < cell.floor_y - config.body.step_height; });
    }
    return 2 * over > r.cells.size();
  };
  for (const Region& r : regions) {
    FloorRegion info;
    info.cells = static_cast<int>(r.cells.size());
    info.area_m2 = double(info.cells) * g * g;
    std::vector<float> heights;
    int covered = 0;
    for (const auto& cell : r.cells) {
      heights.push_back(cell.floor_y);
      // The capsule fits, so nothing is over the cell below the body's height.
      const float x = cell.ix * g, z = cell.iz * g;
      covered += world
                     .ray_cast({x, cell.floor_y + config.body.height, z},
                               {x, cell.floor_y + kIndoorCoverHeight, z})
                     .has_value();
    }
    std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
    info.level_y = heights[heights.size() / 2];
    info.covered = float(covered) / float(r.cells.size());
    info.indoor = 2 * covered > info.cells;
    info.upper = is_upper(r);
    info.seed = r.cells.front();
    survey.info.push_back(info);
  }
  survey.order.resize(regions.size());
  for (std::size_t i = 0; i < regions.size(); ++i) survey.order[i] = i;
  std::stable_sort(survey.order.begin(), survey.order.end(), [&](std::size_t a, std::size_t b) {
    const FloorRegion& p = survey.info[a];
    const FloorRegion& q = survey.info[b];
    const bool p_room = p.indoor && p.area_m2 >= kMinIndoorArea;
    const bool q_room = q.indoor && q.area_m2 >= kMinIndoorArea;
    return std::make_tuple(p.upper, !p_room, -p.cells) <
           std::make_tuple(q.upper, !q_room, -q.cells);
  });
  return survey;
}

}  // namespace

Expected<FloorSurvey> survey_floor(const PhysicsWorld& world, const ProtocolConfig& config) {
  if (const std::string problem = config.validate(); !problem.empty()) {
    return make_error("protocol config", problem);
  }
  const Eigen::AlignedBox3f bounds = world.bounds();
  if (bounds.isEmpty()) return make_error("scene", "has no collision geometry");
  Columns columns{world, config, bounds.max().y() + 1.0f, bounds.min().y() - 1.0f, {}};
  Survey survey = survey_regions(world, config, columns);
  if (survey.regions.empty()) {
    return make_error("scene",
                      "no navigable floor: no upward surface where the agent's capsule fits");
  }
  const float g = config.grid_size;
  FloorSurvey out;
  // A region seeded on a ledge level with another floor (a wall top flush with
  // a roof) floods that floor again: it is listed once, where it comes first.
  std::set<std::tuple<int, int, long>> listed;
  auto cell_key = [](const GridPosition& c) {
    return std::make_tuple(c.ix, c.iz, std::lround(c.floor_y * 1000.0f));
  };
  for (std::size_t i : survey.order) {
    const Region& r = survey.regions[i];
    if (std::any_of(r.cells.begin(), r.cells.end(),
                    [&](const GridPosition& c) { return listed.count(cell_key(c)) > 0; }))
      continue;
    for (const auto& c : r.cells) listed.insert(cell_key(c));
    FloorRegion info = survey.info[i];
    // Start candidates: cells with all eight moves free (else every cell),
    // nearest the region's centroid first, ties by (ix, iz).
    double cx = 0, cz = 0;
    for (const auto& cell : r.cells) cx += cell.ix, cz += cell.iz;
    cx /= double(r.cells.size());
    cz /= double(r.cells.size());
    std::vector<int> candidates;
    for (std::size_t c = 0; c < r.cells.size(); ++c) {
      if (std::all_of(r.moves[c].begin(), r.moves[c].end(), [](int t) { return t >= 0; }))
        candidates.push_back(static_cast<int>(c));
    }
    if (candidates.empty()) {
      for (std::size_t c = 0; c < r.cells.size(); ++c) candidates.push_back(static_cast<int>(c));
    }
    auto key = [&](int c) {
      const auto& cell = r.cells[c];
      return std::make_tuple(std::hypot(cell.ix - cx, cell.iz - cz), cell.ix, cell.iz);
    };
    std::sort(candidates.begin(), candidates.end(), [&](int a, int b) { return key(a) < key(b); });
    for (int c : candidates) {
      const GridPosition& cell = r.cells[c];
      const auto h = start_height(config, columns.at(cell.ix, cell.iz));
      if (h && std::abs(*h - cell.floor_y) <= 1e-3f) {
        info.start = Eigen::Vector2f(cell.ix * g, cell.iz * g);
        info.seed = cell;
        break;
      }
    }
    out.regions.push_back(info);
  }
  return out;
}

Expected<NavGraph> NavGraph::build(const PhysicsWorld& world, const ProtocolConfig& config,
                                   std::optional<Eigen::Vector2f> start) {
  if (const std::string problem = config.validate(); !problem.empty()) {
    return make_error("protocol config", problem);
  }
  const Eigen::AlignedBox3f bounds = world.bounds();
  if (bounds.isEmpty()) return make_error("scene", "has no collision geometry");
  const float g = config.grid_size;
  const float top = bounds.max().y() + 1.0f;
  const float bottom = bounds.min().y() - 1.0f;
  Region best;
  if (start) {
    const int ix = static_cast<int>(std::lround(start->x() / g));
    const int iz = static_cast<int>(std::lround(start->y() / g));
    const auto height = start_height(config, cast_column(world, config, ix, iz, top, bottom));
    if (!height) {
      char where[96];
      std::snprintf(where, sizeof where, "start (%.2f, %.2f)", ix * g, iz * g);
      return make_error(where,
                        "no floor there, or the agent's capsule would be inside an obstacle");
    }
    best = flood_fill(world, config, {ix, iz, *height});
  } else {
    Columns columns{world, config, top, bottom, {}};
    Survey survey = survey_regions(world, config, columns);
    if (survey.regions.empty()) {
      return make_error("scene",
                        "no navigable floor: no upward surface where the agent's capsule fits");
    }
    best = std::move(survey.regions[survey.order.front()]);
  }

  NavGraph graph;
  graph.config_ = config;
  graph.rotations_ = config.rotation_count();
  graph.horizons_ = config.horizon_count();
  graph.per_position_ = graph.rotations_ * graph.horizons_;
  // Positions sorted by (ix, iz) so that indices do not depend on fill order.
  std::vector<int> order(best.cells.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::make_pair(best.cells[a].ix, best.cells[a].iz) <
           std::make_pair(best.cells[b].ix, best.cells[b].iz);
  });
  std::vector<int> rank(order.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  graph.min_ix_ = graph.min_iz_ = 1 << 30;
  int max_ix = -(1 << 30), max_iz = -(1 << 30);
  for (int cell : order) {
    const GridPosition& p = best.cells[cell];
    graph.positions_.push_back(p);
    graph.min_ix_ = std::min(graph.min_ix_, p.ix);
    graph.min_iz_ = std::min(graph.min_iz_, p.iz);
    max_ix = std::max(max_ix, p.ix);
    max_iz = std::max(max_iz, p.iz);
    for (int h = 0; h < kHeadings; ++h) {
      const int target = best.moves[cell][h];
      graph.moves_.push_back(target < 0 ? -1 : rank[target]);
    }
  }
  graph.span_x_ = max_ix - graph.min_ix_ + 1;
  graph.span_z_ = max_iz - graph.min_iz_ + 1;
  graph.lookup_.assign(std::size_t(graph.span_x_) * graph.span_z_, -1);
  for (int p = 0; p < graph.position_count(); ++p) {
    const GridPosition& pos = graph.positions_[p];
    graph.lookup_[std::size_t(pos.ix - graph.min_ix_) * graph.span_z_ + (pos.iz - graph.min_iz_)] =
        p;
  }
  return graph;
}

int NavGraph::position_index(int ix, int iz) const {
  const int dx = ix - min_ix_;
  const int dz = iz - min_iz_;
  if (dx < 0 || dz < 0 || dx >= span_x_ || dz >= span_z_) return -1;
  return lookup_[std::size_t(dx) * span_z_ + dz];
}

AgentPose NavGraph::pose(int state) const {
  const int p = state / per_position_;
  const int r = (state % per_position_) / horizons_;
  const int h = state % horizons_;
  AgentPose pose;
  pose.ix = positions_[p].ix;
  pose.iz = positions_[p].iz;
  pose.floor_y = positions_[p].floor_y;
  pose.rotation = r * config_.rotate_step_deg;
  pose.horizon = config_.horizon_min_deg + h * config_.look_step_deg;
  return pose;
}

int NavGraph::state_of(const AgentPose& pose) const {
  const int p = position_index(pose.ix, pose.iz);
  if (p < 0) return -1;
  if (pose.rotation < 0 || pose.rotation >= 360 || pose.rotation % config_.rotate_step_deg)
    return -1;
  const int dh = pose.horizon - config_.horizon_min_deg;
  if (dh < 0 || dh % config_.look_step_deg || dh / config_.look_step_deg >= horizons_) return -1;
  return p * per_position_ + (pose.rotation / config_.rotate_step_deg) * horizons_ +
         dh / config_.look_step_deg;
}

int NavGraph::next(int state, Action action) const {
  const int p = state / per_position_;
  const int r = (state % per_position_) / horizons_;
  const int h = state % horizons_;
  auto make = [&](int p2, int r2, int h2) { return p2 * per_position_ + r2 * horizons_ + h2; };
  switch (action) {
    case Action::MoveAhead: {
      const int heading = r * config_.rotate_step_deg / 45;
      const int target = moves_[p * kHeadings + heading];
      return target < 0 ? state : make(target, r, h);
    }
    case Action::RotateLeft:  // adds rotate_step (motion.h)
      return make(p, (r + 1) % rotations_, h);
    case Action::RotateRight:
      return make(p, (r + rotations_ - 1) % rotations_, h);
    case Action::LookUp:
      return h > 0 ? make(p, r, h - 1) : state;
    case Action::LookDown:
      return h + 1 < horizons_ ? make(p, r, h + 1) : state;
    case Action::Done:
      return state;
  }
  return state;
}

PathResult shortest_path(const NavGraph& graph, int start, const std::vector<std::uint8_t>& goal) {
  PathResult result;
  const int n = graph.state_count();
  if (start < 0 || start >= n || static_cast<int>(goal.size()) != n) return result;
  std::vector<int> parent(n, -2);
  std::vector<std::int8_t> via(n, -1);
  std::queue<int> frontier;
  parent[start] = -1;
  frontier.push(start);
  int found = goal[start] ? start : -1;
  while (found < 0 && !frontier.empty()) {
    const int s = frontier.front();
    frontier.pop();
    for (Action a : kAllActions) {
      if (a == Action::Done) continue;
      const int t = graph.next(s, a);
      if (parent[t] != -2) continue;
      parent[t] = s;
      via[t] = static_cast<std::int8_t>(a);
      if (goal[t]) {
        found = t;
        break;
      }
      frontier.push(t);
    }
  }
  if (found < 0) return result;
  for (int s = found; s != -1; s = parent[s]) result.states.push_back(s);
  std::reverse(result.states.begin(), result.states.end());
  const float g = graph.config().grid_size;
  for (std::size_t i = 1; i < result.states.size(); ++i) {
    const Action a = static_cast<Action>(via[result.states[i]]);
    result.actions.push_back(a);
    if (a == Action::MoveAhead) {
      const AgentPose from = graph.pose(result.states[i - 1]);
      const AgentPose to = graph.pose(result.states[i]);
      result.length_m += g * std::hypot(double(to.ix - from.ix), double(to.iz - from.iz));
    }
  }
  result.actions.push_back(Action::Done);
  result.found = true;
  result.goal_state = found;
  result.optimal_actions = static_cast<int>(result.actions.size());
  return result;
}

std::vector<int> distances_to_goal(const NavGraph& graph, const std::vector<std::uint8_t>& goal) {
  return detail::reverse_bfs_distances(
      graph.state_count(), [&graph](int s, Action a) { return graph.next(s, a); }, goal);
}

}  // namespace datnav
