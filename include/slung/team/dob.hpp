#pragma once
// Per-vehicle position controller of the team closed loop (seed Section 4.2.2, Fig. 4.17 and its
// reference [31]): PD on the planned position/velocity, the plan's acceleration and cable force as
// feedforward, and a velocity-based disturbance observer that estimates and compensates whatever
// external force the plan did not predict (cable-force error, wind, mass mismatch). No
// communication: each vehicle uses only its own measurements and its own planned trajectory.
// Design, gains and conventions (world z up, force on the vehicle): docs/team_control.md.
#include "slung/core/types.hpp"
#include "slung/sim/attitude_controller.hpp"

namespace slung::team {

/// First-order disturbance observer for m dv/dt = u + d, u known (thrust vector - m g e3 +
/// predicted external force), d unknown:
///   z' = -L z - L (L m v + u),  d_hat = z + L m v   =>   d_hat' = L (d - d_hat).
/// Discretised exactly for a piecewise-constant d over each sample (see docs/team_control.md):
/// d_hat_k = d_hat_{k-1} + L dt (m (v_k - v_{k-1}) / dt - u_{k-1} - d_hat_{k-1}).
class DisturbanceObserver {
 public:
  /// InvalidInput for a non-positive mass or a negative gain.
  DisturbanceObserver(double mass, double gain);  // [kg], L [1/s]
  double gain() const { return gain_; }
  /// Sets d_hat and the velocity memory.
  void reset(const Vec3& velocity, const Vec3& estimate = Vec3::Zero());
  /// One sample: `velocity` measured now, `known_force` = u averaged over the last dt [N].
  /// Requires L dt < 1 (SLUNG_ASSERT). Returns d_hat [N].
  const Vec3& update(double dt, const Vec3& velocity, const Vec3& known_force);
  const Vec3& estimate() const { return d_hat_; }  // [N]

 private:
  double mass_, gain_;
  Vec3 v_prev_ = Vec3::Zero();
  Vec3 d_hat_ = Vec3::Zero();
};

/// Gains of DobPositionController (defaults: docs/team_control.md, tuned on the team examples).
struct DobControllerGains {
  Vec3 kp{4.0, 4.0, 9.0};          // [1/s^2] position gain (acceleration per metre)
  Vec3 kd{3.6, 3.6, 6.0};          // [1/s] velocity gain
  double observer_gain = 6.0;      // [1/s] L of the disturbance observer (0 disables it)
  /// Feedforward look-ahead [s]: the horizontal feedforward is taken from the plan at t + lead_xy
  /// (setpoint delay + attitude time constant 1/|A_h|), the vertical at t + lead_z (delay only).
  /// Negative: derived from the scenario (setpoint_delay, vehicle.attitude_a).
  double lead_xy = -1.0;
  double lead_z = -1.0;
};

/// One sample of a vehicle's plan as the position controller needs it.
struct VehicleReference {
  Vec3 position = Vec3::Zero();      // [m]
  Vec3 velocity = Vec3::Zero();      // [m/s]
  Vec3 acceleration = Vec3::Zero();  // [m/s^2]
  Vec3 cable_force = Vec3::Zero();   // [N] planned cable force ON THE VEHICLE (-T_i)
};

/// F_des = m (a_ff + g e3 - Kp e_p - Kd e_v) - f_cable_ff - d_hat, clipped to the tilt and
/// thrust limits, then thrust = |F_des| and (roll, pitch) with zero yaw from F_des / |F_des|.
/// The observer estimates d = F_ext - f_cable_ff (the unpredicted part).
class DobPositionController {
 public:
  /// InvalidInput for a non-positive mass or gravity.
  DobPositionController(double mass, double gravity, const DobControllerGains& gains, double max_tilt,
                        double thrust_min, double thrust_max);
  const DobControllerGains& gains() const { return g_; }

  void reset(const Vec3& velocity, const Vec3& residual = Vec3::Zero());
  /// One control period of length dt. `p`, `v`: measured; `thrust_vector`: f R e3 applied over the
  /// last period (averaged) [N]; `ref`: plan at t; `ff_xy`, `ff_z`: plan at the look-ahead times
  /// (their acceleration and cable_force are used). No allocation.
  sim::AttitudeSetpoint update(double dt, const Vec3& p, const Vec3& v, const Vec3& thrust_vector,
                               const VehicleReference& ref, const VehicleReference& ff_xy,
                               const VehicleReference& ff_z);
  /// Estimated unpredicted external force d_hat [N] and total external force f_cable_ff + d_hat.
  const Vec3& residual_estimate() const { return dob_.estimate(); }
  const Vec3& force_estimate() const { return force_est_; }
  const Vec3& desired_force() const { return f_des_; }  // [N] last F_des after limits

 private:
  double mass_, gravity_, max_tilt_, thrust_min_, thrust_max_;
  DobControllerGains g_;
  DisturbanceObserver dob_;
  Vec3 last_ff_force_ = Vec3::Zero();  // predicted external force of the last period
  Vec3 force_est_ = Vec3::Zero();
  Vec3 f_des_ = Vec3::Zero();
};

}  // namespace slung::team
