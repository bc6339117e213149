#pragma once
// Team planner pipeline (seed Chapter 3): map -> A* -> load trajectory (Problem 2) -> tension
// histories (Problem 3) -> flatness (Appendix A) -> sampled slung::Result -> dense checker.
//
// Start/goal: the load at rest at scenario.start_load / goal_load with the vehicles in the
// default formation (team::formation_tensions): evenly spaced in azimuth, vehicle 1 toward the
// goal, cable elevation from team::formation_elevation (tension magnitude at the middle of
// [T_min, T_max]). Conventions: docs/team_tension.md, docs/team_flatness.md.
#include <string>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/team/checker.hpp"
#include "slung/team/load_trajectory.hpp"
#include "slung/team/tension.hpp"

namespace slung::team {

struct TeamPlanSettings {
  // Problem 2 (team-A); beta_min is shared with the tensions. The load keeps extra distance from
  // the obstacles so that the vehicles beside it have room (measured on the team examples:
  // with the plain load inflation the tension SOCP is infeasible next to obstacles).
  LoadPlannerSettings load = default_load_settings();
  static LoadPlannerSettings default_load_settings() {
    LoadPlannerSettings s;
    s.inflation_margin = 0.2;       // [m] on top of load.radius
    s.joint_clearance = 0.6;        // [m]
    return s;
  }
  TensionSettings tension;          // Problem 3; samples/sector_vertices/threads/seed are taken
                                    // from scenario.team_planner
  double sample_dt = 0.01;          // [s] output sampling
  bool run_checker = true;
  CheckerSettings checker;
};

struct TeamPlanResult {
  Result result;                    // system "team", command "plan"; timing["stages_ms"]
  std::string failed_stage;         // "" when solved, else "astar" | "load_sampling" | "load_qp" |
                                    // "tension_sampling" | "tension_sectors" | "tension_socp" |
                                    // "flatness" | "checker"
  TeamBounds bounds;
  double formation_elevation = 0.0; // [rad]
  double formation_heading = 0.0;   // [rad] azimuth of vehicle 1
  LoadTrajectoryResult load;
  TensionResult tension;
  CheckReport check;
  Status status() const { return result.status; }
  bool ok() const { return result.status == Status::Solved; }
};

/// Plans for a `system: team` scenario. Throws InvalidInput for bad input (fewer than 2
/// vehicles, separation that does not fit, ...); algorithm outcomes are in result.status with
/// the failing stage in failed_stage and result.message.
TeamPlanResult plan_team(const Scenario& scenario);
TeamPlanResult plan_team(const Scenario& scenario, const TeamPlanSettings& settings);

}  // namespace slung::team
