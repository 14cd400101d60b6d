// Navigation grid and the state graph over (x, z, rotation, horizon).
//
// Reachable grid positions are found by flood fill with exactly the MoveAhead
// test of motion.h, so the grid and a walking agent can never disagree.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"
#include "datnav/nav/motion.h"
#include "datnav/nav/physics.h"

namespace datnav {

struct GridPosition {
  int ix = 0;
  int iz = 0;
  float floor_y = 0;  // m
};

// A grid cell counts as indoor when geometry (a ceiling, a roof, an upper
// floor) lies over it within this height above its floor, m.
inline constexpr float kIndoorCoverHeight = 5.0f;
// Indoor regions smaller than this (m^2; isolated cells under a table, a
// nook) are not preferred over outdoor ones.
inline constexpr double kMinIndoorArea = 2.0;

// One connected floor region of a scene (cells joined by MoveAhead), as
// survey_floor() finds them without a start.
struct FloorRegion {
  int cells = 0;        // reachable grid positions
  double area_m2 = 0;   // cells * grid_size^2
  float level_y = 0;    // median floor height of its cells, m
  float covered = 0;    // fraction of cells with geometry overhead (kIndoorCoverHeight)
  bool indoor = false;  // covered > 0.5: under a roof or ceiling
  bool upper = false;   // lies mostly over another region (a roof, a slab, a wardrobe top)
  GridPosition seed;    // a cell of the region (the start's when there is one)
  // A cell (x, z in m, on the grid) from which NavGraph::build(start) fills
  // exactly this region (a central cell with all eight moves free where
  // possible); absent where no cell qualifies: an upper level lying wholly
  // over another floor, or a floor laid over another surface it hides
  // (terrain running on under a house's floor slab), since a start (x, z)
  // stands on the lowest upward surface under it.
  std::optional<Eigen::Vector2f> start;
};

struct FloorSurvey {
  // In the order of preference of NavGraph::build without a start, so
  // regions[0] is the default: lower levels before upper ones, indoor ones of
  // at least kMinIndoorArea before the rest, then the largest; ties in the
  // order found (x, then z).
  std::vector<FloorRegion> regions;
};

// Every floor region of the scene, each with its area, level, indoor or
// outdoor and a start point. Fails when there is no floor at all.
Expected<FloorSurvey> survey_floor(const PhysicsWorld& world, const ProtocolConfig& config);

class NavGraph {
 public:
  // Flood fill from `start` (x, z in m; snapped to the nearest grid cell), or,
  // when absent, from every cell with floor and headroom, keeping the region
  // survey_floor() prefers: the largest indoor region of the lowest level,
  // else the largest region of the lowest level. A start stands on the
  // lowest upward surface under it. Fails when there is no floor or the start
  // is blocked (no room for the capsule on that lowest surface).
  static Expected<NavGraph> build(const PhysicsWorld& world, const ProtocolConfig& config,
                                  std::optional<Eigen::Vector2f> start = std::nullopt);

  const ProtocolConfig& config() const { return config_; }
  int position_count() const { return static_cast<int>(positions_.size()); }
  int state_count() const { return position_count() * per_position_; }
  const GridPosition& position(int p) const { return positions_[p]; }
  // Grid position index of (ix, iz), or -1 when unreachable.
  int position_index(int ix, int iz) const;

  AgentPose pose(int state) const;
  // State index of a pose, or -1 when its position is unreachable or its
  // rotation / horizon is off the protocol's set.
  int state_of(const AgentPose& pose) const;
  // Successor of a state under an action; a failed action returns `state`.
  int next(int state, Action action) const;
  // MoveAhead successor position of (position, heading index), or -1 when blocked.
  int move_target(int position, int heading) const {
    return moves_[position * rotations_ + heading];
  }

  int rotations() const { return rotations_; }
  int horizons() const { return horizons_; }

 private:
  ProtocolConfig config_;
  int rotations_ = 8;
  int horizons_ = 2;
  int per_position_ = 16;
  int min_ix_ = 0, min_iz_ = 0, span_x_ = 0, span_z_ = 0;
  std::vector<GridPosition> positions_;
  std::vector<int> lookup_;  // (ix - min_ix) * span_z + (iz - min_iz) -> position or -1
  std::vector<int> moves_;   // position * rotations + heading -> position or -1
};

struct PathResult {
  bool found = false;
  std::vector<Action> actions;  // ends with Done when found
  int optimal_actions = 0;      // L*: actions.size(), Done included
  double length_m = 0;          // geodesic length of the path, m
  int goal_state = -1;
  std::vector<int> states;  // visited states, start first, goal last
};

// Breadth-first search from `start` to any state with goal[state] != 0;
// ties are broken by the action order of kAllActions, so paths are deterministic.
PathResult shortest_path(const NavGraph& graph, int start, const std::vector<std::uint8_t>& goal);

// Fewest actions (Done excluded) from every state to the goal set, by one
// reverse BFS; -1 where the goal cannot be reached.
std::vector<int> distances_to_goal(const NavGraph& graph, const std::vector<std::uint8_t>& goal);

}  // namespace datnav
