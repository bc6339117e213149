#pragma once
// A* on the (inflated) occupancy grid, 26-connected without corner cutting, Euclidean step costs
// and the 26-connected grid distance as heuristic
// (admissible and consistent, so the returned path is a shortest grid path).
#include <vector>

#include "slung/core/types.hpp"
#include "slung/team/map.hpp"

namespace slung::team {

enum class AStarStatus {
  Found,
  NoPath,          // goal not reachable through free cells
  StartBlocked,    // start cell occupied or outside the grid
  GoalBlocked,     // goal cell occupied or outside the grid
  ExpansionLimit,  // max_expansions reached
};

const char* to_string(AStarStatus s);

struct AStarSettings {
  std::size_t max_expansions = 0;   // 0 = unlimited
  bool allow_corner_cutting = false; // diagonal moves need the axis-neighbours free too
  /// Optional clearance preference (needs grid.compute_distance_field()): the step cost into a
  /// cell at distance dist from the nearest occupied cell is multiplied by
  /// 1 + clearance_weight * max(0, 1 - dist / clearance_distance). Costs only grow, so the
  /// Euclidean heuristic stays admissible; the path is then optimal for the weighted cost.
  double clearance_weight = 0.0;
  double clearance_distance = 0.5;  // [m]
  /// f = g + heuristic_weight * h. 1 = optimal; > 1 = weighted A* (path cost within this factor
  /// of the optimum, far fewer expansions).
  double heuristic_weight = 1.0;
  /// Without corner cutting: a 6-connected flood fill first, so that an unreachable goal is
  /// reported without an exhaustive search (same answers either way).
  bool reachability_check = true;
};

/// True when `to` is 6-connected to `from` through free cells (both free). Without corner
/// cutting this is exactly A*'s reachability.
bool reachable(const OccupancyGrid& grid, const Index3& from, const Index3& to);

struct AStarResult {
  AStarStatus status = AStarStatus::NoPath;
  std::vector<Index3> cells;        // start cell .. goal cell
  std::vector<Vec3> path;           // [m] start point, interior cell centres, goal point
  double length = 0.0;              // [m] length of `path`
  std::size_t expansions = 0;
  bool found() const { return status == AStarStatus::Found; }
};

AStarResult astar(const OccupancyGrid& grid, const Vec3& start, const Vec3& goal,
                  const AStarSettings& settings = {});

/// Points at equal arc-length spacing along a polyline: n_points >= 2, first = path.front(),
/// last = path.back() (seed Section 3.2.1: A* result interpolated to the n_B + 1 joints).
std::vector<Vec3> resample_polyline(const std::vector<Vec3>& path, int n_points);

}  // namespace slung::team
