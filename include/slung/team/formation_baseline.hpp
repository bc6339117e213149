#pragma once
// Formation-control baseline of seed Section 4.2.4, in the spirit of its ref. [45] (trajectory
// generation for multiple vehicles with safe flight corridors and relative safe flight corridors,
// without the team dynamics):
//
//  * the load trajectory of Problem 2 is used as is (the plan's x_L(t));
//  * one convex QP (Clarabel) for the x-y trajectories of all vehicles, piecewise Bernstein on the
//    load plan's segments, minimising sum_i int |d^r p_i,xy / dt^r|^2 dt (r = cost_order, jerk by
//    default) subject to
//      - start and end at the plan's formation positions at rest (derivatives 1..boundary_order 0),
//      - continuity of the derivatives 0..continuity_order at the joints,
//      - |p_i,xy - x_L,xy| <= r_max on the control points of the difference (second-order cones on
//        the degree-elevated control points; r_max < l, default l cos(beta_min)),
//      - pairwise separation: per segment and pair a separating direction n from the plan's
//        formation (the relative safe flight corridor idea), n . (p_i - p_j) >= min_separation +
//        margin on the control points of p_i - p_j,
//      - obstacles: per segment, vehicle and nearby obstacle a vertical half-plane
//        n . p_i >= h_O(n) + r_vehicle + margin (h_O: support function of the obstacle's
//        horizontal cross-sections over the altitudes the vehicle and its cable can occupy),
//        n the max-margin direction separating the plan's vehicle (and, when possible, load)
//        positions of that segment from the obstacle -- the vehicle's safe flight corridor;
//      - world bounds (when the world has them) shrunk by the vehicle radius;
//  * altitude from the cable length: z_i = z_L + sqrt(l^2 - |p_i,xy - x_L,xy|^2);
//  * cable forces: the static shares T_i = m_L g / (sum_j q_j,z) q_i (no team dynamics), thrust and
//    attitude from the vehicle equation with the exact polynomial accelerations.
// docs/team_control.md, "Formation baseline".
#include <string>
#include <vector>

#include "slung/bernstein/bernstein.hpp"
#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/team/convex.hpp"
#include "slung/team/team_planner.hpp"

namespace slung::team {

struct FormationBaselineSettings {
  int degree = 7;                   // of each vehicle's x-y polynomial per segment
  int cost_order = 3;               // r: 3 = jerk, 4 = snap
  int continuity_order = 3;         // derivatives 0..3 continuous at the joints
  int boundary_order = 3;           // derivatives 1..3 zero at start and end (at rest)
  double max_offset = -1.0;         // [m] r_max; < 0: l cos(beta_min) (the planner's reach)
  double separation_margin = 0.05;  // [m] added to vehicles.min_separation (horizontal distance)
  double clearance_margin = 0.05;   // [m] added to vehicle.radius for the obstacle half-planes
  int direction_samples = 360;      // candidate directions of the max-margin separating search
  double nominal_dt = 0.05;         // [s] plan samples per segment used to place the planes
  ConvexSettings qp = default_qp_settings();
  static ConvexSettings default_qp_settings() {
    ConvexSettings c;
    c.tol_gap_abs = 1e-9;
    c.tol_gap_rel = 1e-8;
    c.tol_feas = 1e-8;
    return c;
  }
};

struct FormationBaselineResult {
  Status status = Status::Infeasible;
  std::string message;
  std::vector<bernstein::PiecewiseBernstein> xy;  // p_i,xy(t), dim 2, one per vehicle
  Trajectory trajectory;            // sampled at the plan's times (the plan's load trajectory)
  double max_offset = 0.0;          // [m] r_max used
  double separation = 0.0;          // [m] required horizontal separation
  int obstacle_planes = 0;          // vehicle-obstacle half-planes imposed (per segment, vehicle)
  int cable_planes = 0;             // of which the plan's load positions are on the free side too
  int nominal_plane_violations = 0; // planes the plan's own vehicle positions do not satisfy
  double min_nominal_plane_margin = 1e9;  // [m] smallest margin of the plan's vehicles to a plane
  double min_nominal_separation = 1e9;    // [m] smallest n . (p_i - p_j) of the plan (sampled)
  double cost = 0.0;                // sum_i int |p_i,xy^(r)|^2 dt
  int cost_order = 0;               // r
  /// [N] |sum_i T_i - m_L (a_L + g e3)| of the reference (max and RMS over the samples): the force
  /// the load equation needs but the static shares do not provide (0 for the proposed plan).
  double max_load_force_residual = 0.0, rms_load_force_residual = 0.0;
  ConvexResult qp;
  double build_ms = 0.0, total_ms = 0.0;
  bool ok() const { return status == Status::Solved; }
  FormationBaselineSummary summary() const;  // settings/diagnostics for the result's extras
};

/// Builds the baseline from a solved team plan (plan.ok(): uses plan.load.trajectory,
/// plan.bounds and the sampled plan for the formation and the separating directions). Throws
/// InvalidInput for an unsolved plan or bad settings; solver outcomes in the result's status.
FormationBaselineResult formation_baseline(const Scenario& sc, const TeamPlanResult& plan,
                                           const FormationBaselineSettings& settings = {});

/// Support function of the obstacle's horizontal cross-sections over z in [z_lo, z_hi] in the
/// horizontal unit direction n: max n . x_xy over obstacle points x with z in the band; -infinity
/// when the obstacle does not reach the band.
double horizontal_support(const Obstacle& ob, const Eigen::Vector2d& n, double z_lo, double z_hi);

}  // namespace slung::team
