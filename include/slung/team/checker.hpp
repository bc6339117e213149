#pragma once
// Dense, planner-independent checker of a sampled team trajectory (seed Chapter 3 system).
// It only reads the sampled slung::Trajectory (positions, attitudes, thrusts, tension vectors)
// and the scenario; none of the planner's convex-hull constraints are reused.
// Checks every sample (<= 0.01 s): cable lengths, tension magnitude in [T_min, T_max] and along
// its cable, vehicle separation, clearance of vehicles (spheres), cables (segments) and the load
// (sphere) to every obstacle (geometry::signed_distance / segment_signed_distance), floor and
// world bounds, thrust range and tilt. Conventions: docs/team_tension.md.
#include <string>
#include <vector>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"

namespace slung::team {

struct CheckerSettings {
  double max_step = 0.01 + 1e-9;    // [s] largest allowed sample spacing
  double length_tol = 1e-3;         // [m] | |x_i - x_L| - l |
  double direction_tol = 1e-3;      // [rad] angle between T_i and x_i - x_L
  double tension_tol = 1e-6;        // [N] slack on [T_min, T_max]
  double clearance_tol = 1e-9;      // [m] slack on every clearance
  double cable_step = 0.25;         // [m] initial sampling of segment_signed_distance (exact: convex)
};

struct CheckReport {
  Status status = Status::Solved;   // Solved | Collision (obstacle/floor/separation) | Infeasible
  std::vector<std::string> failures;  // one line per violated check (first occurrence)
  TeamCheckMetrics metrics;         // every minimum/maximum (metrics.check of a team plan)
  bool ok() const { return failures.empty(); }
};

/// T_min / T_max: the tension bounds the plan promised (TeamBounds).
CheckReport check_team_trajectory(const Scenario& scenario, const Trajectory& trajectory, double tension_min,
                                  double tension_max, const CheckerSettings& settings = {});

}  // namespace slung::team
