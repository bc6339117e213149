// Flight-controller model: delay line + cascaded attitude P / rate PID. docs/truth_model.md.
#include "slung/sim/attitude_controller.hpp"
#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::sim {

namespace {

constexpr double kTimeEps = 1e-9;  // [s] tolerance on delay-line keys

Vec3 clamp_abs(const Vec3& v, const Vec3& limit) { return v.cwiseMax(-limit).cwiseMin(limit); }

void require_positive(const Vec3& v, const char* field) {
  for (int i = 0; i < 3; ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw InvalidInput(fmt::format("{}[{}]", field, i), fmt::format("must be positive and finite, got {}", v[i]));
}

void require_non_negative(const Vec3& v, const char* field) {
  for (int i = 0; i < 3; ++i)
    if (!(v[i] >= 0.0) || !std::isfinite(v[i]))
      throw InvalidInput(fmt::format("{}[{}]", field, i),
                         fmt::format("must be non-negative and finite, got {}", v[i]));
}

}  // namespace

AttitudeSetpoint setpoint_from_tilt(double thrust, double roll_t, double pitch_t, double yaw) {
  AttitudeSetpoint sp;
  sp.thrust = thrust;
  sp.yaw = yaw;
  zyx_from_tilt(roll_t, pitch_t, yaw, sp.roll, sp.pitch);
  return sp;
}

AttitudeController::AttitudeController(const AttitudeControllerParams& p, const Vec3& inertia_diag, double rate_hz)
    : p_(p), inertia_(inertia_diag), dt_(0.0) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    throw InvalidInput(settings::key_of(&SimulationSettings::attitude_rate), fmt::format("must be positive, got {}", rate_hz));
  dt_ = 1.0 / rate_hz;
  require_positive(inertia_diag, "vehicle.inertia");
  require_non_negative(p.attitude_p, "attitude_controller.attitude_p");
  require_non_negative(p.rate_p, "attitude_controller.rate_p");
  require_non_negative(p.rate_i, "attitude_controller.rate_i");
  require_non_negative(p.rate_d, "attitude_controller.rate_d");
  require_positive(p.max_rate, "attitude_controller.max_rate");
  require_positive(p.max_moment, "attitude_controller.max_moment");
  require_non_negative(p.max_integral, "attitude_controller.max_integral");
  if (p.thrust_max > 0.0 && p.thrust_max < p.thrust_min)
    throw InvalidInput("vehicle.thrust_max",
                       fmt::format("must be >= thrust_min = {}, got {}", p.thrust_min, p.thrust_max));
}

void AttitudeController::reset() {
  integral_.setZero();
  prev_rate_.setZero();
  rate_des_.setZero();
  has_prev_ = false;
}

Actuation AttitudeController::update(const AttitudeSetpoint& sp, const Quat& attitude, const Vec3& body_rate) {
  // Attitude error as a body-frame rotation vector: q_e = q^-1 q_des, shortest way round.
  const Quat q = attitude.normalized();
  Quat qe = q.conjugate() * quat_from_zyx(sp.roll, sp.pitch, sp.yaw);
  if (qe.w() < 0.0) qe.coeffs() = -qe.coeffs();
  const Vec3 v = qe.vec();
  const double sn = v.norm();
  const Vec3 err = sn > 1e-12 ? Vec3(v * (2.0 * std::atan2(sn, qe.w()) / sn)) : Vec3(2.0 * v);

  rate_des_ = clamp_abs(p_.attitude_p.cwiseProduct(err), p_.max_rate);
  const Vec3 e = rate_des_ - body_rate;
  const Vec3 rate_dot = has_prev_ ? Vec3((body_rate - prev_rate_) / dt_) : Vec3::Zero();
  prev_rate_ = body_rate;
  has_prev_ = true;

  const Vec3 alpha = p_.rate_p.cwiseProduct(e) + p_.rate_i.cwiseProduct(integral_) - p_.rate_d.cwiseProduct(rate_dot);
  const Vec3 m_raw = inertia_.cwiseProduct(alpha);
  Actuation u;
  u.moment = clamp_abs(m_raw, p_.max_moment);
  // Conditional integration (anti-windup): integrate an axis only while it is not saturated, or
  // when the error drives it out of saturation.
  for (int i = 0; i < 3; ++i) {
    const bool saturated = u.moment[i] != m_raw[i];
    if (!saturated || e[i] * m_raw[i] < 0.0) integral_[i] += e[i] * dt_;
  }
  integral_ = clamp_abs(integral_, p_.max_integral);

  u.thrust = std::max(sp.thrust, p_.thrust_min);
  if (p_.thrust_max > 0.0) u.thrust = std::min(u.thrust, p_.thrust_max);
  return u;
}

SetpointDelay::SetpointDelay(double delay) : delay_(delay) {
  if (!(delay >= 0.0) || !std::isfinite(delay))
    throw InvalidInput(settings::key_of(&SimulationSettings::setpoint_delay), fmt::format("must be non-negative, got {}", delay));
}

void SetpointDelay::reset(const AttitudeSetpoint& initial) {
  current_ = initial;
  queue_.clear();
}

void SetpointDelay::push(double t, const AttitudeSetpoint& sp) {
  SLUNG_ASSERT(queue_.empty() || t >= queue_.back().t - kTimeEps);
  queue_.push_back({t, sp});
}

AttitudeSetpoint SetpointDelay::at(double t) {
  const double due = t - delay_ + kTimeEps;
  while (!queue_.empty() && queue_.front().t <= due) {
    current_ = queue_.front().sp;
    queue_.pop_front();
  }
  return current_;
}

FlightController::FlightController(const AttitudeControllerParams& p, const Vec3& inertia_diag,
                                   const SimulationSettings& s)
    : ctrl_(p, inertia_diag, s.attitude_rate), delay_(s.setpoint_delay) {
  settings::validate(s);
}

void FlightController::reset(const AttitudeSetpoint& initial, double t0) {
  ctrl_.reset();
  delay_.reset(initial);
  t0_ = t0;
  n_updates_ = 0;
  u_ = Actuation{};
  u_.thrust = initial.thrust;
}

const Actuation& FlightController::actuation(double t, const Quat& attitude, const Vec3& body_rate, bool* updated) {
  const bool due = t - t0_ >= static_cast<double>(n_updates_) * ctrl_.period() - kTimeEps;
  if (due) {
    u_ = ctrl_.update(delay_.at(t), attitude, body_rate);
    // Skip sample times already passed (when the caller steps coarser than the controller).
    do ++n_updates_;
    while (t - t0_ >= static_cast<double>(n_updates_) * ctrl_.period() - kTimeEps);
  }
  if (updated) *updated = due;
  return u_;
}

}  // namespace slung::sim
