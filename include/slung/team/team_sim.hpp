#pragma once
// Team closed-loop simulator (seed Sections 4.2.2-4.2.4): n rigid-body multirotors, each with the
// single-vehicle truth model's flight controller (setpoint delay + attitude/rate controller), and a
// point-mass load, joined by stiff unilateral spring-damper cables (a cable can go slack). Each
// vehicle tracks its own planned trajectory with DobPositionController (no communication).
// `simulate_team(..., TeamBaseline::Formation)` flies the formation baseline of seed 4.2.4
// instead: vehicle trajectories generated from the same load trajectory without the team
// dynamics (formation_baseline.hpp). Design, gains and output conventions: docs/team_control.md.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/cable.hpp"
#include "slung/sim/multirotor_body.hpp"
#include "slung/team/dob.hpp"
#include "slung/team/formation_baseline.hpp"

namespace slung::team {

/// Unilateral spring-damper cable (shared with the single-vehicle truth model).
using sim::CableSpring;
using sim::cable_force;

/// Cable model derived from the plan: k such that the planned initial tension stretches the cable by
/// `static_stretch`, rest length l - static_stretch (the load hangs where planned), and
/// c = 2 zeta sqrt(k mu) with mu the reduced mass of a vehicle and its share of the load
/// (near-critical damping of the load-cable mode).
struct CableModelSettings {
  double static_stretch = 1e-3;  // [m]
  double damping_ratio = 1.0;    // zeta [-]
};

struct TeamSimSettings {
  CableModelSettings cable;
  DobControllerGains gains;
  double min_truth_rate = 2000.0;    // [Hz] truth integration rate = max(simulation.truth_rate, this)
  /// Realistic disturbance defaults, used when the scenario does not give simulation.wind_gust_std
  /// / simulation.mass_mismatch (SimulationSettings::*_given false and the value 0): per-vehicle
  /// Ornstein-Uhlenbeck gusts and a true-mass error of vehicles and load. An explicit 0 in the
  /// scenario flies without; so does setting these to 0.
  double default_gust_std = 0.1;     // [N]
  double default_mass_mismatch = 0.03;
  double settle_time = 3.0;          // [s] flown after the end of the plan at most
  double goal_hold = 0.5;            // [s] load at the goal (after the plan's end) for `reached`
  /// false: a collision is recorded (status `collision`, metrics.collision_time) but the flight
  /// goes on to the end (there is no contact model), so that RMSEs cover the whole flight.
  bool stop_on_collision = true;
  // Test push: force on vehicle `push_vehicle` during [push_start, push_start + push_duration).
  int push_vehicle = -1;             // < 0: none
  Vec3 push_force = Vec3::Zero();    // [N]
  double push_start = 0.0, push_duration = 0.0;  // [s]
  FormationBaselineSettings formation;  // TeamBaseline::Formation (simulate_team)
};

/// Physical parameters of the team truth model (true values, mass mismatch applied).
struct TeamTruthParams {
  double load_mass = 0.976;            // [kg]
  std::vector<double> vehicle_mass;    // [kg] one per vehicle
  Vec3 inertia{0.03, 0.03, 0.05};      // [kg m^2] diagonal
  double gravity = kDefaultGravity;    // [m/s^2]
  CableSpring cable;
  int count() const { return static_cast<int>(vehicle_mass.size()); }
};

/// n MultirotorBody + point-mass load + CableSpring, with one sim::FlightController per vehicle,
/// stepped with RK4 at `rate_hz` (zero-order hold on actuation and external forces).
/// Packed state: [x_L v_L] then per vehicle [p v quat(w,x,y,z) Omega] (13). No allocation in step().
class TeamTruthModel {
 public:
  /// InvalidInput for fewer than 2 vehicles, rate < 1000 Hz, or bad physical parameters.
  TeamTruthModel(const TeamTruthParams& p, const sim::AttitudeControllerParams& ctrl, const SimulationSettings& s,
                 double rate_hz);

  int count() const { return p_.count(); }
  const TeamTruthParams& params() const { return p_; }
  double dt() const { return h_; }
  double time() const { return t0_ + static_cast<double>(k_) * h_; }

  /// Load at rest state and vehicle states; `initial` setpoints are assumed held before t0.
  void reset(const Vec3& load_position, const Vec3& load_velocity, const std::vector<sim::RigidBodyState>& vehicles,
             const std::vector<sim::AttitudeSetpoint>& initial, double t0 = 0.0);
  void command(int i, double t, const sim::AttitudeSetpoint& sp) { fc_[static_cast<std::size_t>(i)].command(t, sp); }
  /// Advances one step with world forces on the vehicles (`vehicle_force[i]`, count() entries) and
  /// on the load held over it. Returns the number of cables that went from taut to slack.
  int step(const Vec3* vehicle_force, const Vec3& load_force = Vec3::Zero());

  Vec3 load_position() const { return x_.segment<3>(0); }
  Vec3 load_velocity() const { return x_.segment<3>(3); }
  sim::RigidBodyState vehicle(int i) const;
  const sim::Actuation& actuation(int i) const { return u_[static_cast<std::size_t>(i)]; }
  /// Cable force on the load at the current state [N] and whether cable i is taut.
  Vec3 cable_force(int i, bool* taut = nullptr) const;
  bool taut(int i) const { return taut_[static_cast<std::size_t>(i)]; }
  long long slack_events() const { return slack_events_; }

 private:
  void derivative(const Eigen::VectorXd& x, const Vec3* vehicle_force, const Vec3& load_force,
                  Eigen::VectorXd& xdot) const;
  TeamTruthParams p_;
  std::vector<sim::MultirotorBody> bodies_;
  std::vector<sim::FlightController> fc_;
  std::vector<sim::Actuation> u_;
  std::vector<char> taut_;
  double h_;
  double t0_ = 0.0;
  long long k_ = 0;
  long long slack_events_ = 0;
  Eigen::VectorXd x_, k1_, k2_, k3_, k4_, tmp_;
};

/// Per-sample quantities of a planned team trajectory (sampled slung::Trajectory) that the
/// controllers use: acceleration from the vehicle equation a_i = (f_i R_i e3 - T_i)/m_i - g e3 (seed
/// (3.1), exact for a flatness-generated plan) and the cable force on the vehicle -T_i.
struct TeamReference {
  Trajectory trajectory;                       // the plan (reference output)
  std::vector<std::vector<Vec3>> acceleration; // [vehicle][sample] [m/s^2]
  double dt = 0.01;                            // [s] sample spacing
  /// Reference of vehicle i at time t (linear interpolation, held after the end).
  VehicleReference at(int i, double t) const;
  double duration() const { return trajectory.t.empty() ? 0.0 : trajectory.t.back(); }
};
TeamReference make_team_reference(const Trajectory& plan, double vehicle_mass, double gravity);

/// The simplified "formation_static" stand-in (kept for comparison; the seed-4.2.4 baseline after
/// its ref. [45] is formation_baseline() in formation_baseline.hpp): the same load trajectory;
/// vehicle i keeps the plan's horizontal formation shape relative to the load with its centroid
/// above the load (the net horizontal tension that accelerates the load is dropped),
/// |x-y offset| <= 0.95 l, altitude from the cable length z_i = z_L + sqrt(l^2 - |offset|^2).
/// Tensions are the static shares T = m_L g / sum_j q_jz q_i; velocities by central differences;
/// thrust and attitude from the vehicle equation.
Trajectory formation_static_trajectory(const Scenario& sc, const Trajectory& plan);

/// Hover reference (for tests): load at rest at `load_position`, vehicles evenly spaced in azimuth
/// at cable elevation `elevation` with static tensions, `duration` long, sampled every 0.01 s.
Trajectory hover_trajectory(const Scenario& sc, const Vec3& load_position, double elevation, double duration);

/// Flies a sampled team reference (plan or baseline) from its initial state (vehicles in the plan's
/// formation, load at rest) and returns slung-result/1 content: trajectory (flown) and reference
/// (planned) sampled at the control rate, metrics (docs/team_control.md), status reached |
/// collision | slack | not_reached | diverged.
Result fly_team(const Scenario& sc, const Trajectory& reference, std::uint64_t seed,
                const TeamSimSettings& settings = {});

/// Which vehicle trajectories simulate_team flies (docs/team_control.md):
///  None            - the team plan (the proposed method);
///  Formation       - the seed-4.2.4 formation baseline after its ref. [45] (formation_baseline():
///                    x-y QP per vehicle with the load leash, separation and obstacle planes);
///  FormationStatic - the simplified stand-in formation_static_trajectory().
enum class TeamBaseline { None, Formation, FormationStatic };
/// "none" | "formation" | "formation_static"
const char* to_string(TeamBaseline b);

/// Plans with plan_team, then flies the plan or the chosen baseline built from the same load
/// trajectory. A failed plan (or a failed baseline QP) is returned with its status; nothing flown.
Result simulate_team(const Scenario& sc, std::uint64_t seed, TeamBaseline baseline,
                     const TeamSimSettings& settings = {});
/// formation_baseline = true: TeamBaseline::Formation.
Result simulate_team(const Scenario& sc, std::uint64_t seed, bool formation_baseline);
Result simulate_team(const Scenario& sc, std::uint64_t seed, bool formation_baseline, const TeamSimSettings& settings);

}  // namespace slung::team
