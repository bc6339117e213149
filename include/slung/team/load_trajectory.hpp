#pragma once
// Load trajectory generation of the team planner, seed Section 3.2 (Problem 2):
//   A* on the inflated grid -> joints -> Algorithm 4 sampling with soft waypoints (3.15)-(3.17)
//   -> safe flight corridors (axis-aligned boxes) -> load QP with corridor, acceleration (3.18)
//   and clearance (3.19) constraints, solved with Clarabel.
// Derivation of the bounds and every convention: docs/team_load.md.
#include <cstdint>
#include <string>
#include <vector>

#include "slung/bernstein/bernstein.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/team/astar.hpp"
#include "slung/team/convex.hpp"
#include "slung/team/map.hpp"

namespace slung::team {

inline constexpr double kDefaultBetaMin = 0.7853981633974483;  // [rad] 45 deg

/// Fig. 3.3 bounds generalised to n vehicles (docs/team_load.md). beta is the cable elevation
/// angle above the horizontal plane.
struct TeamBounds {
  int vehicles = 3;                 // n
  double beta_min = kDefaultBetaMin;  // [rad] lowest allowed cable elevation
  double beta_max = 0.0;            // [rad] acos(R_min / l), R_min = delta_I / (2 sin(pi / n))
  double hover_radius = 0.0;        // [m] R_min, horizontal load-vehicle distance at beta_max
  double tension_min = 0.0;         // [N] T_min = m_L g / (n sin beta_max)
  double tension_max = 0.0;         // [N] T_max = m_L g / (n sin beta_min)
  double theta_collision = 0.0;     // [rad] 2 asin(delta_I / (2 l cos beta_min)), horizontal angle
                                    // between two cables whose vehicles are delta_I apart
  double accel_max = 0.0;           // [m/s^2] a_max (horizontal)
  double delta_max = 0.0;           // [m] l cos beta_min, max horizontal vehicle displacement
};

/// Throws InvalidInput (field named) when n < 2, masses/length/separation are not positive,
/// the separation does not fit (delta_I >= 2 l sin(pi/n)... see docs) or beta_min >= beta_max.
TeamBounds team_bounds(int vehicles, double load_mass, double gravity, double cable_length,
                       double min_separation, double beta_min = kDefaultBetaMin);
/// Same from scenario.team.count, scenario.load.mass, scenario.gravity, scenario.cable.length,
/// scenario.team.min_separation.
TeamBounds team_bounds(const Scenario& scenario, double beta_min = kDefaultBetaMin);

struct LoadPlannerSettings {
  int degree = 11;                  // d_L, seed (3.7)
  int cost_order = 6;               // r of (3.12): eta_L
  int continuity_order = 5;         // eta = 0..5 of (3.14)
  int boundary_order = 5;           // eta = 0..eta_L-1 of (3.13): at rest at start and goal
  double waypoint_weight = 1e-4;    // w of (3.15), relative to H_L / max|H_L| (docs/team_load.md)
  double c_distance = 0.5;          // c_distance of Algorithm 4 (sampling radius scale)
  double joint_clearance = 0.3;     // [m] interior joints are moved up the distance field towards
                                    // this clearance before sampling (0 = seed: A* joints as is)
  double astar_clearance_weight = 0.0;    // A* step-cost penalty near obstacles (AStarSettings)
  double astar_clearance_distance = 0.5;  // [m]
  double astar_heuristic_weight = 1.0;    // weighted A* (AStarSettings::heuristic_weight)
  double max_sampling_radius = 1.0; // [m] cap on epsilon^k
  double check_dt = 0.05;           // [s] collision-check step of the samples (Algorithm 4 "dt")
  bool sample_z = false;            // perturb z too (seed: only x, y are sampled)
  bool exact_feasible_count = false;  // collision-check every sample (slow) instead of checking in
                                      // increasing cost order until the cheapest feasible one
  double beta_min = kDefaultBetaMin;  // [rad] see TeamBounds
  double inflation_margin = 0.05;   // [m] added to load.radius for the grid inflation
  double column_height = -1.0;      // [m] free height above the load; < 0 -> cable.length
  double corridor_max_extent = 3.0; // [m] cap on how far a corridor grows from its seed box
  // Polytope corridors (docs/team_load.md), when Problem 2 is infeasible on boxes: the segment's
  // chord (joint to joint of the best sample) wrapped in half-spaces tangent to the nearest
  // occupied cells, inside a box of +-polytope_extent around the chord. Unlike boxes they follow
  // diagonal passages, and consecutive ones share a ball around their joint. A segment whose
  // chord is not free keeps its box. Boxes come first: they keep the load further from the
  // obstacles, which leaves the team more room (measured: team_cluttered fails on polytopes).
  bool polytope_corridors = true;
  double polytope_extent = 2.0;     // [m]
  bool split_axes = true;           // box corridors: Problem 2 as one QP per axis (the same
                                    // optimum; false: the three axes in one QP)
  bool clearance_constraints = true;  // (3.19)
  bool acceleration_constraints = true;  // (3.18)
  double boundary_speed_tol = 1e-6; // internal
  ConvexSettings qp = default_qp_settings();  // Clarabel settings of Problem 2
  static ConvexSettings default_qp_settings() {
    ConvexSettings c;
    // Iterative refinement: 3 steps per KKT solve instead of Clarabel's 10 (measured on
    // team_cluttered, thread-quiet minimum of 9: 26.5 ms with the defaults, 12.8 with none, same
    // 14-15 iterations). With none, the joints' 5th-derivative continuity falls to ~1.7e-4
    // relative (LoadTrajectory.SolvesClutteredScenario asks 1e-4); 1-3 steps keep it.
    c.refine_max_iter = 3;
    return c;
  }
  // Time allocation for team_planner.segments / segment_duration `auto` (0): duration =
  // max(min_duration, path length / cruise_speed + ramp_time), in segments of auto_segment_duration.
  double cruise_speed = 1.0;        // [m/s] (the seed's 12 m in 15 s: 0.8)
  double ramp_time = 2.0;           // [s] speeding up and slowing down
  double min_duration = 4.0;        // [s]
  double auto_segment_duration = 1.0;  // [s] the seed's
  int min_segments = 3;
};

enum class LoadStage { None, AStarNoPath, SamplingInfeasible, LoadQpInfeasible };
/// "none" | "astar_no_path" | "sampling_infeasible" | "load_qp_infeasible"
const char* to_string(LoadStage s);

/// Safe flight corridor of one segment: every point inside is free. The box [lower, upper],
/// intersected (polytope corridors) with the half-spaces normals[r] . x <= offsets[r].
struct Corridor {
  Vec3 lower = Vec3::Zero();        // [m]
  Vec3 upper = Vec3::Zero();        // [m]
  std::vector<Vec3> normals;        // unit; empty for a box corridor
  std::vector<double> offsets;      // [m]
  bool polytope() const { return !normals.empty(); }
  bool contains(const Vec3& p, double tol = 0.0) const {
    if ((p.array() < lower.array() - tol).any() || (p.array() > upper.array() + tol).any()) return false;
    for (std::size_t r = 0; r < normals.size(); ++r)
      if (normals[r].dot(p) > offsets[r] + tol) return false;
    return true;
  }
};

/// Polytope corridor around the chord [p0, p1] on the grid: the box [p0, p1] +- extent (inside
/// the grid), cut by a half-space for every occupied cell with a free face neighbour that is not
/// already outside, nearest first: the plane through the cell's point closest to the chord,
/// normal to the closest pair. The cells' cubes lie outside, the chord inside. Returns false
/// (corridor untouched) when the chord touches an occupied cell.
bool polytope_corridor(const OccupancyGrid& map, const Vec3& p0, const Vec3& p1, double extent, Corridor& out);

struct LoadStageTimings {
  double map_ms = 0.0;              // grid + inflation + distance transform
  double astar_ms = 0.0;
  double sampling_ms = 0.0;         // Algorithm 4 incl. KKT factorization
  double corridor_ms = 0.0;
  double qp_ms = 0.0;               // Problem 2 build + Clarabel
  double total_ms = 0.0;
};

struct LoadTrajectoryResult {
  Status status = Status::Infeasible;
  LoadStage failed_stage = LoadStage::None;   // set when status != Solved
  std::string message;
  bernstein::PiecewiseBernstein trajectory;   // x_L(t), dim 3, degree d_L (valid when Solved)
  bernstein::PiecewiseBernstein initial;      // best sample of Algorithm 4 (valid after sampling)
  std::vector<Corridor> corridors;            // one per segment
  bool polytope_corridors = false;            // the QP was infeasible on boxes and solved (or
                                              // failed) on polytopes (a segment whose chord is not
                                              // free keeps its box)
  std::vector<Vec3> astar_path;               // [m]
  std::vector<Vec3> joints;                   // [m] n_B + 1 interpolated joints
  std::vector<double> sampling_radius;        // [m] epsilon^k per joint
  int samples = 0;                            // drawn (team_planner.samples)
  int checked_samples = 0;                    // collision-checked (all if exact_feasible_count)
  int feasible_samples = 0;                   // collision-free among the checked ones
  bool corridor_compatible = false;           // best sample's joint boxes are free (else the
                                              // cheapest merely collision-free sample was used)
  double best_sample_cost = 0.0;              // int |x_L^(6)|^2 dt of the best sample
  double cost = 0.0;                          // int |x_L^(6)|^2 dt of the result (from the QP's
                                              // derivative variables, docs/team_load.md sec. 7)
  TeamBounds bounds;
  int segments = 0;                           // n_B used (team_planner.segments or auto)
  double segment_duration = 0.0;              // [s] used
  double team_clearance = 0.0;                // [m] extra horizontal inflation of the map the path was
                                              // planned on (team_room_map; set by plan_team)
  ConvexResult qp;                            // Problem 2 solver output
  LoadStageTimings timing;
  bool ok() const { return status == Status::Solved; }
};

/// Plans the load trajectory of seed Problem 2 from scenario.start_load to scenario.goal_load
/// (at rest) with scenario.team_planner (segments, segment_duration, samples, grid_resolution,
/// threads, seed). Throws InvalidInput for bad settings or a start/goal outside the world.
LoadTrajectoryResult plan_load_trajectory(const Scenario& scenario, const LoadPlannerSettings& settings = {});
/// Same on a prebuilt map (inflated for the load; see load_map()).
LoadTrajectoryResult plan_load_trajectory(const Scenario& scenario, const OccupancyGrid& map,
                                          const LoadPlannerSettings& settings = {});
/// The map plan_load_trajectory builds: inflation = load.radius + inflation_margin,
/// column height (room for vehicles), with the distance field computed.
/// With fields = false, the occupancy only (compute_distance_field and compute_integral later).
OccupancyGrid load_map(const Scenario& scenario, const LoadPlannerSettings& settings = {}, bool fields = true);
/// Room for the team (docs/team_load.md): the load map inflated horizontally by `extra` more
/// (the world's sides count as walls when bounded), with distance field and integral, so that a
/// path on it keeps the team's footprint clear of obstacles.
OccupancyGrid team_room_map(const Scenario& scenario, const OccupancyGrid& load_map, double extra);
/// The same from the load map's horizontal_sq_distance (one transform for several levels).
/// With fields = false the distance field and the integral are left out (plan_team computes
/// them only once the level's start reaches its goal).
OccupancyGrid team_room_map(const Scenario& scenario, const OccupancyGrid& load_map,
                            const std::vector<float>& horizontal_sq, double extra, bool fields = true);

}  // namespace slung::team
