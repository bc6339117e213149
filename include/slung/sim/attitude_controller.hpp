#pragma once
// Low-level flight controller of the truth model: a pure setpoint delay line followed by a cascaded
// attitude P / body-rate PID controller with moment saturation, run at a fixed rate with zero-order
// hold. Tuned so that setpoint -> roll/pitch is close to the first-order model of seed (2.9)
// (A_h = -7.904, B_h = 7.979); structure, gains and the identified match: docs/truth_model.md.
// Reusable per vehicle by the team truth model.
#include <deque>

#include "slung/core/settings.hpp"
#include "slung/core/types.hpp"
#include "slung/sim/multirotor_body.hpp"

namespace slung::sim {

/// What the high-level controller sends to the flight controller.
struct AttitudeSetpoint {
  double thrust = 0.0;  // [N] collective thrust
  double roll = 0.0;    // [rad] ZYX Euler roll
  double pitch = 0.0;   // [rad] ZYX Euler pitch
  double yaw = 0.0;     // [rad] ZYX Euler yaw
};

/// Setpoint from the first-order model's input u = [f, roll~_des, pitch~_des] (seed (2.13)) and a
/// heading: the yaw-compensated tilt is converted with zyx_from_tilt.
AttitudeSetpoint setpoint_from_tilt(double thrust, double roll_t, double pitch_t, double yaw);

/// Gains are normalised by the inertia (they are angular-acceleration gains), so one tuning fits
/// any VehicleParams::inertia: M = J (Kp e + Ki int e - Kd dOmega/dt), e = Omega_des - Omega,
/// Omega_des = K_att * (attitude error), then |M_i| <= max_moment_i.
struct AttitudeControllerParams {
  Vec3 attitude_p{10.0, 10.0, 4.0};     // [1/s] K_att (roll, pitch, yaw)
  Vec3 rate_p{60.0, 60.0, 20.0};        // [1/s] Kp on the body-rate error
  Vec3 rate_i{0.0, 0.0, 0.0};           // [1/s^2] Ki (0: the cable is attached at the CoM, no bias torque)
  Vec3 rate_d{0.0, 0.0, 0.0};           // [-] Kd on the measured body-rate derivative
  Vec3 max_rate{6.0, 6.0, 3.0};         // [rad/s] |Omega_des_i| limit
  Vec3 max_moment{3.0, 3.0, 1.0};       // [N m] |M_i| limit (motor authority)
  Vec3 max_integral{5.0, 5.0, 5.0};     // [rad/s] |int e| limit (anti-windup)
  double thrust_min = 0.0;              // [N] collective thrust limits applied to the setpoint;
  double thrust_max = 0.0;              // [N]   thrust_max <= 0 disables the limit
};

/// Cascaded attitude / rate controller with zero-order hold. Holds only the integrator and the
/// previous rate; no allocation.
class AttitudeController {
 public:
  /// Throws InvalidInput for a non-positive rate, inertia or gain limits.
  AttitudeController(const AttitudeControllerParams& p, const Vec3& inertia_diag, double rate_hz);

  const AttitudeControllerParams& params() const { return p_; }
  double period() const { return dt_; }  // [s]

  /// Clears the integrator and the derivative memory.
  void reset();
  /// One controller update (call once per period); returns the actuation to hold until the next.
  Actuation update(const AttitudeSetpoint& sp, const Quat& attitude, const Vec3& body_rate);
  /// Body-rate setpoint of the last update [rad/s].
  const Vec3& rate_setpoint() const { return rate_des_; }

 private:
  AttitudeControllerParams p_;
  Vec3 inertia_;
  double dt_;
  Vec3 integral_ = Vec3::Zero();
  Vec3 prev_rate_ = Vec3::Zero();
  Vec3 rate_des_ = Vec3::Zero();
  bool has_prev_ = false;
};

/// Pure time delay on setpoints, keyed by time: at(t) returns the newest setpoint pushed at a time
/// <= t - delay (to within 1e-9 s, so that commands issued on a grid are not lost to rounding), or
/// the initial setpoint when none is that old yet. Pushes must have non-decreasing times.
class SetpointDelay {
 public:
  explicit SetpointDelay(double delay = 0.0);  // [s], >= 0 (InvalidInput otherwise)

  double delay() const { return delay_; }
  void reset(const AttitudeSetpoint& initial);
  void push(double t, const AttitudeSetpoint& sp);
  /// Delayed setpoint at time t; also drops entries that can no longer be returned (t non-decreasing).
  AttitudeSetpoint at(double t);
  std::size_t size() const { return queue_.size(); }

 private:
  struct Entry {
    double t;
    AttitudeSetpoint sp;
  };
  double delay_;
  AttitudeSetpoint current_;
  std::deque<Entry> queue_;
};

/// One vehicle's flight controller as the truth model runs it: SetpointDelay + AttitudeController
/// scheduled at SimulationSettings::attitude_rate with zero-order hold between updates. Reused per
/// vehicle by the team truth model.
class FlightController {
 public:
  /// Uses s.attitude_rate (>= 250 Hz, else InvalidInput) and s.setpoint_delay.
  FlightController(const AttitudeControllerParams& p, const Vec3& inertia_diag, const SimulationSettings& s);

  const AttitudeController& controller() const { return ctrl_; }
  const SetpointDelay& delay_line() const { return delay_; }
  double period() const { return ctrl_.period(); }  // [s]

  /// Clears the controller; `initial` is the setpoint assumed held before t0.
  void reset(const AttitudeSetpoint& initial, double t0 = 0.0);
  /// Setpoint issued at time t (non-decreasing); it reaches the controller at t + setpoint_delay.
  void command(double t, const AttitudeSetpoint& sp) { delay_.push(t, sp); }
  /// Actuation to apply from time t (non-decreasing) until the next call. The controller runs when a
  /// sample time t0 + k / attitude_rate is due (to within 1e-9 s); otherwise the held value is returned.
  const Actuation& actuation(double t, const Quat& attitude, const Vec3& body_rate, bool* updated = nullptr);
  const Actuation& held() const { return u_; }

 private:
  AttitudeController ctrl_;
  SetpointDelay delay_;
  double t0_ = 0.0;
  long long n_updates_ = 0;
  Actuation u_;
};

}  // namespace slung::sim
