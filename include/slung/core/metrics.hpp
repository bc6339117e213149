#pragma once
// Typed metrics, timing and extras of a result (format `slung-result/1`, docs/formats.md). The
// algorithms fill these structs; slung/io/result_io.hpp turns them into JSON. Field names are the
// JSON keys; `std::optional` marks a value that may be absent, and where the format writes `null`
// (a value that does not exist, docs/formats.md) the comment says so. No JSON here.
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "slung/core/status.hpp"
#include "slung/core/types.hpp"

namespace slung {

/// {median, mean, min, max, count} of a list of values (summarize(); written `{}` when absent).
struct SummaryStats {
  double median = 0.0, mean = 0.0, min = 0.0, max = 0.0;
  std::size_t count = 0;
};
/// Statistics of the values, std::nullopt for none.
std::optional<SummaryStats> summarize(std::vector<double> values);

// ---------------------------------------------------------------------------------------------
// metrics

/// Smallest signed distances [m] of the bodies to the obstacles; null (std::nullopt) when there
/// is no obstacle (team: or none within the cable's reach).
struct BodyClearances {
  std::optional<double> vehicle, cable, load;
};

struct ObstacleClearance {  // metrics.min_clearance.per_obstacle[]
  std::size_t obstacle = 0;
  std::string name;
  double vehicle = 0.0, cable = 0.0, load = 0.0;  // [m]
};

/// `min_clearance` of the single-vehicle results: per_obstacle is always written (maybe empty).
struct SingleClearances : BodyClearances {
  std::vector<ObstacleClearance> per_obstacle;
};

/// Dense check of a single-vehicle trajectory (sim::check_single); the top level of a single plan's
/// metrics.
struct SingleCheckMetrics {
  SingleClearances min_clearance;
  double min_floor_clearance = 0.0;   // [m]
  double min_cable_tension = 0.0;     // [N]
  double max_tilt_deg = 0.0;
  double max_cable_angle_deg = 0.0;   // from the vertical
  std::array<double, 2> thrust_range{0.0, 0.0};  // [N] min, max
  std::string dense_check;            // "passed" or the first failed check
};

struct SinglePlannerMetrics {  // metrics.planner of a single plan
  int outer_iterations = 0;
  int iterations = 0;
  double cost = 0.0;
  double max_violation = 0.0;
  int solves = 0;
  double horizon_s = 0.0;
  std::string minkowski;
};

/// `system: single`, `command: plan`.
struct SinglePlanMetrics : SingleCheckMetrics {
  SinglePlannerMetrics planner;
  double final_goal_distance = 0.0;  // [m]
  double final_speed = 0.0;          // [m/s] the larger of load and vehicle speed at the last sample
};

struct SlackMetrics {
  int events = 0;
  double duration_s = 0.0, longest_s = 0.0;
};

struct CableModelMetrics {
  double stiffness_n_m = 0.0, damping_n_s_m = 0.0, rest_length_m = 0.0;
};

/// `system: single`, `command: simulate`.
struct SingleSimMetrics {
  double load_rmse = 0.0, vehicle_rmse = 0.0;  // [m]
  Vec3 load_rmse_axis = Vec3::Zero(), vehicle_rmse_axis = Vec3::Zero();
  SingleClearances min_clearance;
  double min_floor_clearance = 0.0;
  double min_cable_tension = 0.0;     // [N] of the elastic truth cable; 0 if it went slack
  bool taut = true;
  SlackMetrics slack;
  CableModelMetrics cable_model;
  double max_cable_angle_deg = 0.0;
  bool goal_reached = false;
  double final_goal_distance = 0.0;
  double flight_time = 0.0;
  std::size_t replans = 0;
  std::map<std::string, int> planner_status_counts;  // statuses of the 10 Hz replans
  std::map<std::string, int> mpc_status_counts;      // per 100 Hz tick
  int mpc_tension_floor_steps = 0;
  std::uint64_t seed = 0;
};

/// The team's dense checker (team::check_team_trajectory): metrics.check of a team plan.
struct TeamCheckMetrics {
  std::size_t samples = 0;
  double max_step_s = 0.0;
  double max_cable_length_error_m = 0.0;
  double max_tension_direction_error_rad = 0.0;
  double min_tension_n = 0.0, max_tension_n = 0.0;
  double tension_min_bound_n = 0.0, tension_max_bound_n = 0.0;
  std::optional<double> min_separation_m;         // null: not defined (+inf)
  std::optional<double> min_clearance_vehicle_m;  // null: no obstacle (within reach)
  std::optional<double> min_clearance_cable_m;
  std::optional<double> min_clearance_load_m;
  double min_floor_clearance_m = 0.0;
  std::optional<double> min_world_bounds_margin_m;  // null: no world bounds
  double min_thrust_n = 0.0, max_thrust_n = 0.0;
  double max_tilt_deg = 0.0;
  bool passed = false;
};

/// `system: team`, `command: plan` (also a team simulate whose plan failed). Stages set their
/// values as they run: what a failed stage did not reach is absent.
struct TeamPlanMetrics {
  // the sampled plan (flatness) and its dense check; absent when no plan was sampled
  std::optional<double> duration_s, max_moment_nm, max_body_rate_rad_s;
  std::optional<TeamCheckMetrics> check;
  std::optional<double> team_room_m;
  std::optional<int> team_room_attempts;
  std::optional<int> load_samples, load_feasible_samples;
  std::optional<double> load_cost;
  std::optional<int> tension_samples;
  std::optional<bool> tension_initialization_feasible;
  std::optional<int> socp_passes;
  std::optional<double> tension_cost;
  std::optional<int> socp_iterations;
  std::optional<std::string> baseline;  // a team simulate whose formation baseline failed
};

struct RmsErrors {  // per axis [m], [m/s]
  Vec3 position = Vec3::Zero(), velocity = Vec3::Zero();
};

struct VehicleRms {
  int vehicle = 0;
  Vec3 position = Vec3::Zero(), velocity = Vec3::Zero();
  Vec3 max_abs_observer_estimate_n = Vec3::Zero();
};

struct TeamRmse {
  RmsErrors load;
  std::vector<VehicleRms> vehicles;
};

struct DisturbanceMetrics {
  double wind_gust_std_n = 0.0;
  std::array<double, 3> wind_mean_n{0.0, 0.0, 0.0};
  double mass_mismatch = 0.0;
  double noise_position_m = 0.0, noise_velocity_m_s = 0.0, noise_attitude_rad = 0.0;
};

struct TeamControllerMetrics {
  Vec3 kp = Vec3::Zero(), kd = Vec3::Zero();
  double observer_gain = 0.0;
  double lead_xy_s = 0.0, lead_z_s = 0.0;
  double truth_rate_hz = 0.0, control_rate_hz = 0.0;
};

/// `system: team`, `command: simulate` (team::fly_team; simulate_team adds `baseline`).
struct TeamSimMetrics {
  TeamRmse rmse;
  double load_rmse = 0.0, vehicle_rmse = 0.0;
  Vec3 load_rmse_axis = Vec3::Zero(), vehicle_rmse_axis = Vec3::Zero();
  BodyClearances min_clearance;
  double min_floor_clearance = 0.0;
  double min_inter_vehicle_distance = 0.0;
  long long slack_events = 0;
  bool taut = true;
  double min_cable_tension = 0.0, max_cable_tension = 0.0;
  bool goal_reached = false;
  std::optional<double> collision_time;  // null: no collision
  double final_goal_distance = 0.0;
  double flight_time = 0.0;
  double plan_duration = 0.0;
  std::uint64_t seed = 0;
  DisturbanceMetrics disturbances;
  CableModelMetrics cable_model;
  TeamControllerMetrics controller;
  std::optional<std::string> baseline;  // "none" | "formation" | "formation_static"
};

/// The `metrics` object: which one is set by the command (std::monostate: written `{}`).
using ResultMetrics = std::variant<std::monostate, SinglePlanMetrics, SingleSimMetrics, TeamPlanMetrics, TeamSimMetrics>;

// ---------------------------------------------------------------------------------------------
// timing [ms]

struct SinglePlanTiming {
  double planner_ms = 0.0;  // the complete plan
};

struct SingleSimTiming {  // per 10 Hz replan and per 100 Hz MPC tick
  std::optional<SummaryStats> planner_ms, mpc_ms;
};

struct StageTime {
  std::string name;  // "map", "astar", "load_sampling", ... (docs/formats.md)
  double ms = 0.0;
};

struct TeamPlanTiming {
  std::optional<std::vector<StageTime>> stages_ms;  // written as an object {name: ms}; absent when
                                                    // the time limit ended a stage
  double total_ms = 0.0;
  /// The time of a stage, std::nullopt when it did not run.
  std::optional<double> stage(std::string_view name) const {
    if (stages_ms)
      for (const StageTime& s : *stages_ms)
        if (s.name == name) return s.ms;
    return std::nullopt;
  }
};

struct TeamSimTiming {
  double planner_ms = 0.0;  // the team plan's total
  std::optional<double> formation_baseline_ms;
};

/// The `timing` object (std::monostate: written `{}`).
using ResultTiming = std::variant<std::monostate, SinglePlanTiming, SingleSimTiming, TeamPlanTiming, TeamSimTiming>;

// ---------------------------------------------------------------------------------------------
// extras: optional top-level keys

struct SafetyEllipsoids {  // {vehicle: {radius, half_height}, cable: {radius}, load: {radius}}
  double vehicle_radius = 0.0, vehicle_half_height = 0.0;
  double cable_radius = 0.0;
  double load_radius = 0.0;
};

struct TensionBounds {
  double min = 0.0;          // [N]
  std::optional<double> max;  // [N]; null: no upper bound (single)
};

struct TimeSeries {
  std::vector<double> t, ms;
};

struct TimingSeries {  // single simulate: every replan and MPC tick
  TimeSeries planner, mpc;
};

struct ClearanceSeries {  // per recorded sample [s], [m]
  std::vector<double> t, vehicle, cable, load;
};

struct FormationInfo {
  double elevation_deg = 0.0, heading_deg = 0.0;
};

struct CorridorBox {
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();
};

struct CorridorPolytope {  // {x : A x <= b}
  std::vector<Vec3> A;
  std::vector<double> b;
};

struct CorridorInfo {
  std::size_t segment = 0;
  double t0 = 0.0, t1 = 0.0;
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // bounding box
  std::vector<CorridorBox> boxes;              // written when not empty
  std::vector<CorridorPolytope> polytopes;     // written when not empty
};

struct SectorInfo {
  int vehicle = 0;
  int segment = 0;
  double t0 = 0.0, t1 = 0.0;
  bool shared = true;
  bool free_space = false;
  std::vector<Vec3> vertices;  // [m] cable-length scaled
};

struct ElasticDiagnosisInfo {
  std::string family;
  int segment = -1;
  int vehicle_a = -1, vehicle_b = -1;
  double max_slack_n = 0.0, total_slack_n = 0.0;
};

struct FormationBaselineSummary {  // team::FormationBaselineResult::summary()
  std::string method;
  Status status = Status::Infeasible;
  std::string message;
  double max_offset_m = 0.0, separation_m = 0.0;
  int obstacle_planes = 0, cable_planes = 0, nominal_plane_violations = 0;
  double min_nominal_plane_margin_m = 0.0, min_nominal_separation_m = 0.0;
  double cost = 0.0;
  int cost_order = 0;
  double max_load_force_residual_n = 0.0, rms_load_force_residual_n = 0.0;
  int qp_iterations = 0;
  double qp_ms = 0.0, build_ms = 0.0, total_ms = 0.0;
};

/// Optional top-level keys of a result (docs/formats.md), written when set.
struct ResultExtras {
  std::optional<SafetyEllipsoids> safety_ellipsoids;
  std::optional<TensionBounds> tension_bounds;
  std::optional<TimingSeries> timing_series;
  std::optional<ClearanceSeries> clearance_series;
  std::optional<FormationInfo> formation;
  std::optional<std::vector<CorridorInfo>> corridors;
  std::optional<std::vector<SectorInfo>> sectors;
  std::optional<ElasticDiagnosisInfo> elastic_diagnosis;
  std::optional<FormationBaselineSummary> formation_baseline;
};

}  // namespace slung
