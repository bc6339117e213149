#pragma once
// Settings structs with documented defaults. Every field can be overridden from the scenario's
// optional `planner:`, `controller:`, `simulation:` and `team_planner:` sections (docs/formats.md).
#include <array>
#include <cstdint>
#include <string>

namespace slung {

/// How the Minkowski sum of a system ellipsoid and an obstacle ellipsoid is over-approximated.
enum class MinkowskiMethod {
  TraceMin,     // seed (2.20): the member of the outer family minimising the trace
  Directional,  // the member tight along the centre-to-centre direction (less conservative)
};

/// Single-vehicle AL-iLQR planner, seed Section 2.2 / Table 4.1.
struct PlannerSettings {
  int horizon = 80;                 // N_T, number of inputs
  double dt = 0.05;                 // [s] discretization step (RK4)
  int max_outer_iter = 30;          // augmented-Lagrangian updates
  int max_inner_iter = 5;           // iLQR iterations per outer iteration (inexact inner solves)
  int max_total_iter = 400;         // total iLQR iterations over all outer iterations
  double time_budget_s = 0.09;      // [s] wall-time budget (replanning runs at 10 Hz)
  double constraint_tol = 1e-3;     // accepted violation of c(x) = p^T Q^-1 p - 1 >= 0 (dimensionless)
  double inner_tol = 1e-4;          // relative cost decrease that ends an iLQR solve
  double penalty_init = 10.0;       // initial mu of the state (collision, floor) constraints
  double input_penalty_init = 30.0; // initial mu of the input constraints (thrust range, tilt)
  double penalty_scale = 10.0;      // mu <- mu * scale on insufficient progress
  double penalty_max = 1e8;
  double near_active = 0.01;        // constraints with 0 <= c < this add their curvature mu g g' to the
                                    //     iLQR expansion (not their gradient): a step cannot switch on a
                                    //     stiff term unseen (docs/planner.md); 0 = off
  double margin = 0.05;             // [m] extra clearance added to every obstacle semi-axis (tracking errors)
  double huber_radius = 3.0;        // [m] beyond this the goal's position cost grows linearly (0: never)
  double min_tension_ratio = 0.2;   // planned cable tension >= this x m_L g (margin against slack)
  double constraint_substep = 0.01; // [s] state constraints also every this between nodes (<= dt)
  MinkowskiMethod minkowski = MinkowskiMethod::Directional;
  int stage_culling_from = 2;       // more obstacles than this: each stage evaluates only those whose
                                    //     relevance radius reaches its state (k-d trees; the same plan,
                                    //     docs/maps.md)
  // Complete plans (`slung plan`, plan::plan_to_goal): the trajectory must end with the load within
  // goal_tolerance of the goal and load and vehicle slower than goal_speed_tolerance; the horizon
  // is chosen from the task and may grow up to max_duration.
  double goal_tolerance = 0.05;       // [m]
  double goal_speed_tolerance = 0.05; // [m/s]
  double max_duration = 120.0;        // [s] longest complete plan
  // Diagonal weights of (2.14), Table 4.1. State order [x_L q v_L w roll~ pitch~].
  std::array<double, 14> q_diag{300, 300, 90, 30, 30, 30, 60, 60, 60, 10, 10, 10, 1000, 1000};
  std::array<double, 14> l_diag{300, 300, 90, 30, 30, 30, 60, 60, 60, 10, 10, 10, 1000, 1000};
  std::array<double, 3> r_diag{10, 200, 200};
  // The same for the time-delay model, state [x_L q v_L w x_Fx x_Fy], input the desired force:
  // the first-order weights carried over through F_xy ~ (m_M + m_L) g x angle (1000 / rad^2 ->
  // 1.5 / N^2, 200 / rad^2 -> 0.3 / N^2; docs/model_time_delay.md).
  std::array<double, 14> time_delay_q_diag{300, 300, 90, 30, 30, 30, 60, 60, 60, 10, 10, 10, 1.5, 1.5};
  std::array<double, 14> time_delay_l_diag{300, 300, 90, 30, 30, 30, 60, 60, 60, 10, 10, 10, 1.5, 1.5};
  std::array<double, 3> time_delay_r_diag{0.3, 0.3, 10};
  // Weight [1/(N^2 s)] of |u_xy - x_F|^2, the instantaneous jump of the Pade output when the
  // input changes: without it the planner exploits the approximant's inverse response (an
  // artefact: the real vehicle holds its force) and replans fail (docs/model_time_delay.md).
  double time_delay_jump_weight = 20.0;
};

/// SLQ model predictive controller, seed Section 2.3.
struct ControllerSettings {
  double dt = 0.05;                 // [s] discretization step of the prediction (the MPC runs at
                                    //     SimulationSettings::control_rate, 100 Hz, re-solving each tick)
  int horizon_min = 10;             // H_min (steps)
  int horizon_max = 20;             // H_max (steps)
  double k_adaptive = 4.0;          // [steps/m] H = round(k * distance to goal)
  int max_iter = 2;                 // SLQ iterations per MPC step (warm started)
  double input_delay = 0.02;        // [s] known actuation delay compensated by forward prediction
  int max_line_search = 6;
  double k_line = 3.0;              // alpha = 10^(-k_line (i-1)/(max_line-1))
  double stop_tol = 1e-6;           // stop_SLQ, relative
  double min_tension_ratio = 0.1;   // the thrust is raised so that the model's cable tension stays
                                    //     >= this x m_L g (0: off; the planner plans with 0.2)
  std::array<double, 14> q_diag{300, 300, 300, 30, 30, 30, 60, 60, 60, 10, 10, 10, 100, 100};
  std::array<double, 14> l_diag{300, 300, 300, 30, 30, 30, 60, 60, 60, 10, 10, 10, 100, 100};
  std::array<double, 3> r_diag{1, 20, 20};
  // The time-delay model's (as PlannerSettings'): 100 / rad^2 -> 0.15 / N^2, 20 / rad^2 -> 0.03 / N^2.
  std::array<double, 14> time_delay_q_diag{300, 300, 300, 30, 30, 30, 60, 60, 60, 10, 10, 10, 0.15, 0.15};
  std::array<double, 14> time_delay_l_diag{300, 300, 300, 30, 30, 30, 60, 60, 60, 10, 10, 10, 0.15, 0.15};
  std::array<double, 3> time_delay_r_diag{0.03, 0.03, 1};
  double time_delay_jump_weight = 0.0;  // [1/(N^2 s)] as PlannerSettings' (0: off)
};

/// Closed-loop simulation (seed 4.1), truth model and disturbances.
struct SimulationSettings {
  double duration = 20.0;           // [s] maximum flight time
  double truth_rate = 1000.0;       // [Hz] truth-model integration rate
  double attitude_rate = 500.0;     // [Hz] low-level attitude controller rate (>= 250)
  double setpoint_delay = 0.02;     // [s] pure delay on thrust/attitude setpoints
  double replan_rate = 10.0;        // [Hz]
  double control_rate = 100.0;      // [Hz]
  bool model_planner_delay = true;  // a new plan takes effect only after the planner's latency
  double planner_latency = 0.05;    // [s] that latency; fixed so runs are reproducible (< 0: measured time)
  // Sensor noise, standard deviations (realistic motion-capture + IMU defaults).
  double noise_position = 0.002;    // [m]
  double noise_velocity = 0.01;     // [m/s]
  double noise_attitude = 0.003;    // [rad]
  double noise_cable_angle = 0.005; // [rad] cable direction estimate
  double noise_cable_rate = 0.02;   // [rad/s]
  // Wind: constant mean + Ornstein-Uhlenbeck gusts, as a force on the vehicle [N].
  std::array<double, 3> wind_mean{0, 0, 0};  // [N]
  double wind_gust_std = 0.0;       // [N]
  double wind_gust_tau = 1.0;       // [s]
  double mass_mismatch = 0.0;       // relative error of the true masses, e.g. 0.05 = +5 %
  std::uint64_t seed = 1;
  double goal_tolerance = 0.15;     // [m] load distance to goal for `reached`
  double goal_speed_tolerance = 0.2;  // [m/s]
  double max_slack_duration = 0.5;    // [s] single: a slack interval longer than this ends the flight (`slack`)
  // Set by the scenario reader when the key is present, so that an explicit 0 can be told from
  // "not given": the team simulator uses its realistic disturbance defaults only where the key is
  // absent (docs/team_control.md). Not written by scenario_to_json.
  bool wind_gust_std_given = false;
  bool mass_mismatch_given = false;
};

/// Team planner, seed Chapter 3 / Table 4.3.
struct TeamPlannerSettings {
  int segments = 0;                 // n_B; 0 = auto (from the load path's length; the seed: 15)
  double segment_duration = 0.0;    // [s]; 0 = auto (1 s per segment; the seed: 1 s)
  int samples = 20000;              // Algorithm 4/5 samples
  int sector_vertices = 8;          // n_nu
  double grid_resolution = 0.1;     // [m]
  int threads = 0;                  // 0 = hardware concurrency
  std::uint64_t seed = 1;
};

/// A map of the world read from a file (`map:`, docs/formats.md "map"): a point cloud (PLY or
/// PCD) or an OctoMap (.bt/.ot), together with the scenario's primitives. Paths are relative to
/// the scenario file (the reader resolves them; the normalized JSON holds them as written).
struct SceneMapSettings {
  std::string point_cloud;          // PLY (.ply) or PCD (.pcd) file, ascii or binary; "" none
  std::string octomap;              // OctoMap file (.bt binary or .ot full); "" none
  double resolution = 0.1;          // [m] point clouds: every point is a ball of radius resolution/2
  bool resolution_given = false;    // set by the reader (an OctoMap has its own resolution)
  double block_size = 0.4;          // [m] single planner: occupied space as one box per block
  int view_points = 100000;         // decimated points a result carries for the viewer
};

}  // namespace slung
