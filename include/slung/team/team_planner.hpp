#pragma once
// Team planner pipeline (seed Chapter 3): map -> A* -> load trajectory (Problem 2) -> tension
// histories (Problem 3) -> flatness (Appendix A) -> sampled slung::Result -> dense checker.
//
// Start/goal: the load at rest at scenario.start_load / goal_load with the vehicles in the
// default formation (team::formation_tensions): evenly spaced in azimuth, vehicle 1 toward the
// goal, cable elevation from team::formation_elevation (tension magnitude at the middle of
// [T_min, T_max]). Conventions: docs/team_tension.md, docs/team_flatness.md.
#include <string>
#include <vector>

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
  // Room for the team: plan the load path with the formation's footprint clear where the scene
  // allows (levels: room_fractions of the footprint beyond the load inflation, then none; the
  // first level on which the load and tension stages solve). false = the seed's load map only.
  bool team_room = true;
  std::vector<double> room_fractions = {1.0, 0.75, 0.5, 0.25};  // of the footprint, the default
                                    // levels (a quarter centres the load in windows a file just
                                    // passes; three quarters: cylinder fields where the full room
                                    // closes a gap for the load and half leaves the team too little)
  int room_level_passes = 8;        // sequential elastic passes of Problem 3 on levels before the last
                                    // (0 before 2026-12-18, session 14: four-vehicle forests 44, 64
                                    // and 80 solve on a room level only with them; they run only
                                    // where that level's first solve is infeasible)
  std::vector<double> room_levels;  // [m] explicit levels, tried in this order (0 = the plain load
                                    // map; not added unless listed); empty = the default above
  // Tension range (docs/team_tension.md): physical limits (taut cables, thrust to spare) instead
  // of the seed's equal-share [T_min, T_max]; the default formation and the load's a_max keep the
  // seed's bounds.
  bool physical_tension_bounds = true;
  double tension_min_share = 0.5;   // T_min = share * m_L g / n
  double thrust_reserve = 0.15;     // T_max = (1 - reserve) * thrust_max - m_V g
  TensionSettings tension;          // Problem 3; samples/sector_vertices/threads/seed are taken
                                    // from scenario.team_planner
  // Teams of large_team vehicles or more plan their tensions at this degree instead of
  // tension.degree (measured on family (c), six vehicles: degree 9 solved 58/60 scenes against
  // 53/60 at 7; on 3-4 vehicles it was no better; five vehicles since 2026-12-18: cylinders seed
  // 15 swung a vehicle to 39.6 deg of tilt at degree 7, docs/team_benchmark.md).
  // 0 = tension.degree for every team.
  int large_team = 5;
  int large_team_tension_degree = 9;
  // On the last room level, when Problem 3 is infeasible with tension.sector_pieces sectors per
  // segment, it is planned once more with this many (shorter windows: each sector sees less of
  // the load's motion, so it is less restrictive; measured on forests, docs/team_benchmark.md).
  // 0 or <= sector_pieces: no second try.
  int fallback_sector_pieces = 4;
  // On the last room level, when Problem 2 is infeasible with `segments: auto`, the load is
  // planned once more with this factor times as many segments over the same duration (shorter
  // corridors follow the sample more closely; measured on forests, docs/team_benchmark.md).
  // <= 1: no second try.
  double fallback_segment_factor = 1.5;
  // On any room level, when Problem 3 stays infeasible (on the last level also after the
  // finer-sector try) with `segments: auto`, the load is planned once more on that level's map at
  // this factor times load.cruise_speed, and Problem 3 once more on it with tension.sector_pieces
  // and tension.sequential_passes (also on levels before the last: this is the level's last
  // try). The sector of each part of a segment then covers half the load's motion, and there are
  // more segments (measured on forests, docs/team_benchmark.md). Outside (0, 1): no slower try.
  double fallback_cruise_factor = 0.5;
  double sample_dt = 0.01;          // [s] output sampling
  bool run_checker = true;
  CheckerSettings checker;
};

struct TeamPlanResult {
  Result result;                    // system "team", command "plan": TeamPlanMetrics, TeamPlanTiming
  std::string failed_stage;         // "" when solved, else "astar" | "load_sampling" | "load_qp" |
                                    // "tension_sampling" | "tension_sectors" | "tension_socp" |
                                    // "flatness" | "checker"
  TeamBounds bounds;                // the seed's (Fig. 3.3): formation, a_max
  double tension_min = 0.0;         // [N] range of Problem 3 and the checker
  double tension_max = 0.0;         // [N]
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
