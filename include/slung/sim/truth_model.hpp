#pragma once
// Truth model of the closed-loop simulator: the full model of seed (2.1), derived from Newton's laws
// (docs/truth_model.md), i.e. a multirotor rigid body plus a point-mass load on a taut massless cable
// of length l attached at the vehicle's centre of mass, driven by the flight-controller model of
// attitude_controller.hpp. Independent of the 14-state planning model (slung/model/first_order.hpp);
// only the measured-state layout model::State is shared (disturbance.hpp).
//
// Conventions: world z up, gravity -g e3; q = x_M - x_L (from the load up to the vehicle), |q| = l;
// w is the cable's angular velocity (dq/dt = w x q, w . q = 0); quaternion body -> world (w, x, y, z).
#include <Eigen/Core>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/cable.hpp"
#include "slung/sim/multirotor_body.hpp"

namespace slung::sim {

/// Physical parameters of the truth model (true, not nominal, values).
struct TruthParams {
  double mass_vehicle = 2.473;        // [kg] m_M
  double mass_load = 0.152;           // [kg] m_L
  double cable_length = 1.2;          // [m] l
  double gravity = kDefaultGravity;   // [m/s^2] g
  Vec3 inertia{0.03, 0.03, 0.05};     // [kg m^2] diagonal of J_M
  /// From a scenario; with `apply_mass_mismatch` both masses are nominal * (1 + simulation.mass_mismatch).
  static TruthParams from(const Scenario& sc, bool apply_mass_mismatch = true);
};

/// The 18-DOF state (19 numbers: the quaternion has one redundant component).
struct TruthState {
  Vec3 load_position = Vec3::Zero();  // [m] x_L
  Vec3 load_velocity = Vec3::Zero();  // [m/s] v_L
  Vec3 cable = Vec3(0, 0, 1.2);       // [m] q = x_M - x_L, |q| = l
  Vec3 cable_rate = Vec3::Zero();     // [rad/s] w, perpendicular to q
  Quat attitude = Quat::Identity();   // body -> world
  Vec3 body_rate = Vec3::Zero();      // [rad/s] Omega, body frame

  Vec3 vehicle_position() const { return load_position + cable; }                        // x_M [m]
  Vec3 vehicle_velocity() const { return load_velocity + cable_rate.cross(cable); }     // v_M [m/s]
  /// Load at rest at `load_position`, cable vertical, vehicle level with heading `yaw`.
  static TruthState at_rest(const Vec3& load_position, double cable_length, double yaw = 0.0);
};

/// Packed state for integration: [x_L v_L q w quat(w,x,y,z) Omega].
inline constexpr int kTruthNx = 19;
using TruthVector = Eigen::Matrix<double, kTruthNx, 1>;
struct TruthIdx {
  static constexpr int xL = 0, vL = 3, q = 6, w = 9, att = 12, rate = 16;
};
TruthVector pack(const TruthState& x);
TruthState unpack(const TruthVector& v);

/// External world-frame forces, held constant over a truth step (wind, pushes) [N].
struct ExternalForces {
  Vec3 vehicle = Vec3::Zero();  // [N] on the multirotor
  Vec3 load = Vec3::Zero();     // [N] on the load
};

/// Taut-cable slung-load dynamics (seed (2.1) with external forces). Immutable; no allocation.
class SlungDynamics {
 public:
  explicit SlungDynamics(const TruthParams& p);  // InvalidInput for non-positive masses/length/inertia
  const TruthParams& params() const { return p_; }
  const MultirotorBody& body() const { return body_; }

  /// d/dt of the packed state; optionally the cable tension T [N] (force T q/l on the load,
  /// -T q/l on the vehicle; T < 0 means a taut cable would have to push: it is slack).
  void derivative(const TruthVector& x, const Actuation& u, const ExternalForces& ext, TruthVector& xdot,
                  double* tension = nullptr) const;
  /// Tension implied by the state and the forces [N], seed-free closed form (docs/truth_model.md).
  double tension(const TruthState& x, const Actuation& u, const ExternalForces& ext = {}) const;
  /// One RK4 step of length h with zero-order hold on u and ext, followed by project().
  /// Optional outputs: the tension at the start of the step and the smallest over the four RK4 stages.
  void step(TruthVector& x, const Actuation& u, const ExternalForces& ext, double h,
            double* min_tension = nullptr, double* start_tension = nullptr) const;
  /// Restores the constraints after a step: unit quaternion, |q| = l and w . q = 0, keeping the
  /// centre of mass position and velocity (hence linear momentum) unchanged.
  void project(TruthVector& x) const;

  /// Kinetic + gravitational potential energy [J] (potential zero at z = 0).
  double energy(const TruthState& x) const;
  /// Total linear momentum m_L v_L + m_M v_M [kg m/s].
  Vec3 momentum(const TruthState& x) const;

 private:
  TruthParams p_;
  MultirotorBody body_;
};

/// Per-step report of SlungTruthModel::step.
struct TruthStepInfo {
  double tension = 0.0;           // [N] at the start of the step with the inputs applied over it
  double min_tension = 0.0;       // [N] smallest over the RK4 stages (slack when < 0)
  Vec3 tension_force = Vec3::Zero();  // [N] force the cable applies to the load, T q / l
  Actuation actuation;            // thrust and moments applied over the step (after saturation)
  bool controller_updated = false;  // the attitude controller ran at the start of this step
};

/// Single-vehicle truth model = SlungDynamics + SetpointDelay + AttitudeController, stepped at
/// SimulationSettings::truth_rate with the controller at attitude_rate (zero-order hold) on setpoints
/// delayed by setpoint_delay. Usage: reset(), then repeatedly command(t, sp) when the high-level
/// controller produces a setpoint and step(ext) to advance by one truth period.
class SlungTruthModel {
 public:
  /// Throws InvalidInput for truth_rate < 1000 Hz, attitude_rate < 250 Hz or > truth_rate,
  /// a negative setpoint_delay, or bad physical parameters.
  SlungTruthModel(const TruthParams& p, const AttitudeControllerParams& ctrl, const SimulationSettings& s);
  /// From a scenario: true masses with mass_mismatch, thrust limits of the vehicle, default gains.
  static SlungTruthModel from(const Scenario& sc);

  const SlungDynamics& dynamics() const { return dyn_; }
  const TruthParams& params() const { return dyn_.params(); }
  double dt() const { return h_; }          // [s] truth step
  double time() const { return t0_ + static_cast<double>(k_) * h_; }  // [s]
  const TruthState& state() const { return x_; }
  const Actuation& actuation() const { return u_; }
  const FlightController& flight_controller() const { return fc_; }

  /// Sets time, state and the setpoint assumed to have been held before t0 (fills the delay line),
  /// and resets the controller.
  void reset(const TruthState& x0, const AttitudeSetpoint& initial, double t0 = 0.0);
  /// Issues a setpoint at time t (it reaches the controller at t + setpoint_delay).
  void command(double t, const AttitudeSetpoint& sp) { fc_.command(t, sp); }
  /// Advances one truth period with the external forces held over it.
  TruthStepInfo step(const ExternalForces& ext = {});
  /// Tension [N] at the current state with the current actuation and `ext`.
  double tension(const ExternalForces& ext = {}) const { return dyn_.tension(x_, u_, ext); }
  /// Hover setpoint (m_M + m_L) g at level attitude and heading `yaw` (true masses).
  AttitudeSetpoint hover_setpoint(double yaw = 0.0) const;

 private:
  SlungDynamics dyn_;
  FlightController fc_;
  double h_;             // [s] truth step
  double t0_ = 0.0;
  long long k_ = 0;      // truth steps since reset
  TruthState x_;
  TruthVector xv_ = TruthVector::Zero();
  Actuation u_;
};

/// Single-vehicle truth model with an elastic cable: the multirotor rigid body and the point-mass
/// load joined by a unilateral spring-damper (CableSpring), so a cable can go slack and catch the
/// load again; `slung simulate` flies this one (docs/truth_model.md). Same interface as
/// SlungTruthModel; state() reports cable = x_M - x_L (its length is the stretched one) and
/// cable_rate = q x (v_M - v_L) / |q|^2. Packed state [x_L v_L x_M v_M quat(w,x,y,z) Omega]; RK4 at
/// SimulationSettings::truth_rate; no allocation in step().
class ElasticSlungTruthModel {
 public:
  /// Throws InvalidInput like SlungTruthModel, and for a non-positive rest length or stiffness.
  ElasticSlungTruthModel(const TruthParams& p, const CableSpring& cable, const AttitudeControllerParams& ctrl,
                         const SimulationSettings& s);
  /// From a scenario: true masses with mass_mismatch; the cable stretched by 1 mm under the nominal
  /// load's weight (rest length l - 1 mm), critically damped (sim::cable_from_static_stretch).
  static ElasticSlungTruthModel from(const Scenario& sc);

  const TruthParams& params() const { return p_; }
  const CableSpring& cable() const { return cable_; }
  double dt() const { return h_; }
  double time() const { return t0_ + static_cast<double>(k_) * h_; }
  const TruthState& state() const { return x_; }
  const Actuation& actuation() const { return u_; }
  const FlightController& flight_controller() const { return fc_; }

  /// Sets time and state (the vehicle at x0.load_position + x0.cable, its velocity
  /// v_L + w x q) and the setpoint held before t0, and resets the controller.
  void reset(const TruthState& x0, const AttitudeSetpoint& initial, double t0 = 0.0);
  void command(double t, const AttitudeSetpoint& sp) { fc_.command(t, sp); }
  /// Advances one truth period. TruthStepInfo::tension / min_tension are the signed spring
  /// tension (cable_tension_signed) at the start and the smallest over the RK4 stages: < 0 means
  /// the cable was slack during the step.
  TruthStepInfo step(const ExternalForces& ext = {});
  /// Cable tension now [N] (>= 0; 0 when slack). `ext` is accepted for interface parity.
  double tension(const ExternalForces& ext = {}) const;
  AttitudeSetpoint hover_setpoint(double yaw = 0.0) const;

 private:
  using Vector = Eigen::Matrix<double, 19, 1>;
  void derivative(const Vector& x, const ExternalForces& ext, Vector& xd, double* signed_tension) const;
  void refresh_state();
  TruthParams p_;
  CableSpring cable_;
  MultirotorBody body_;
  FlightController fc_;
  double h_;
  double t0_ = 0.0;
  long long k_ = 0;
  Vector xv_ = Vector::Zero();
  TruthState x_;
  Actuation u_;
};

}  // namespace slung::sim
