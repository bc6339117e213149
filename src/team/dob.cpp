// Disturbance observer and position controller of the team closed loop, see include/slung/team/dob.hpp
// and docs/team_control.md.
#include "slung/team/dob.hpp"

#include <algorithm>
#include <cmath>

#include "slung/core/error.hpp"
#include "slung/sim/multirotor_body.hpp"

namespace slung::team {

DisturbanceObserver::DisturbanceObserver(double mass, double gain) : mass_(mass), gain_(gain) {
  if (!(mass > 0)) throw InvalidInput("vehicle.mass", "disturbance observer needs a positive mass");
  if (!(gain >= 0)) throw InvalidInput("observer_gain", "must be >= 0");
}

void DisturbanceObserver::reset(const Vec3& velocity, const Vec3& estimate) {
  v_prev_ = velocity;
  d_hat_ = estimate;
}

const Vec3& DisturbanceObserver::update(double dt, const Vec3& velocity, const Vec3& known_force) {
  const double a = gain_ * dt;  // L dt
  SLUNG_ASSERT(a < 1.0);
  // z-form of docs/team_control.md, written directly in d_hat.
  d_hat_ += a * (mass_ * (velocity - v_prev_) / dt - known_force - d_hat_);
  v_prev_ = velocity;
  return d_hat_;
}

DobPositionController::DobPositionController(double mass, double gravity, const DobControllerGains& gains,
                                             double max_tilt, double thrust_min, double thrust_max)
    : mass_(mass), gravity_(gravity), max_tilt_(max_tilt), thrust_min_(thrust_min), thrust_max_(thrust_max),
      g_(gains), dob_(mass, gains.observer_gain) {
  if (!(gravity > 0)) throw InvalidInput("gravity", "must be positive");
}

void DobPositionController::reset(const Vec3& velocity, const Vec3& residual) {
  dob_.reset(velocity, residual);
  last_ff_force_.setZero();
  force_est_ = residual;
  f_des_.setZero();
}

sim::AttitudeSetpoint DobPositionController::update(double dt, const Vec3& p, const Vec3& v,
                                                    const Vec3& thrust_vector, const VehicleReference& ref,
                                                    const VehicleReference& ff_xy, const VehicleReference& ff_z) {
  const Vec3 ge3(0, 0, gravity_);
  // Observer on the unpredicted force: known part = thrust - m g e3 + predicted cable force.
  if (g_.observer_gain > 0) dob_.update(dt, v, thrust_vector - mass_ * ge3 + last_ff_force_);
  const Vec3& d_hat = dob_.estimate();
  const Vec3 ff_force(ff_xy.cable_force.x(), ff_xy.cable_force.y(), ff_z.cable_force.z());
  const Vec3 ff_acc(ff_xy.acceleration.x(), ff_xy.acceleration.y(), ff_z.acceleration.z());
  last_ff_force_ = ref.cable_force;  // what the plan predicts acts on the vehicle now
  force_est_ = ref.cable_force + d_hat;
  const Vec3 ep = p - ref.position, ev = v - ref.velocity;
  Vec3 F = mass_ * (ff_acc + ge3 - g_.kp.cwiseProduct(ep) - g_.kd.cwiseProduct(ev)) - ff_force - d_hat;
  // Limits: vertical component within the thrust range, tilt <= max_tilt (horizontal part scaled).
  const double fz_min = std::max(1e-3, thrust_min_ * std::cos(max_tilt_));
  if (F.z() < fz_min) F.z() = fz_min;
  const double h = F.head<2>().norm(), h_max = F.z() * std::tan(max_tilt_);
  if (h > h_max) F.head<2>() *= h_max / h;
  double f = F.norm();
  if (thrust_max_ > thrust_min_ && f > thrust_max_) {
    F *= thrust_max_ / f;
    f = thrust_max_;
  }
  f_des_ = F;
  double roll_t = 0.0, pitch_t = 0.0;
  sim::tilt_from_direction(F / f, roll_t, pitch_t);
  return sim::setpoint_from_tilt(f, roll_t, pitch_t, 0.0);
}

}  // namespace slung::team
