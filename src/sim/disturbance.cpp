// Seeded disturbances and measurement noise; docs/truth_model.md.
#include "slung/sim/disturbance.hpp"
#include "slung/core/settings_table.hpp"

#include <cmath>
#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/sim/multirotor_body.hpp"

namespace slung::sim {

namespace {

/// Unit vectors e1, e2 with (e1, e2, n) orthonormal; deterministic in n.
void tangent_basis(const Vec3& n, Vec3& e1, Vec3& e2) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = n.cross(a).normalized();
  e2 = n.cross(e1);
}

}  // namespace

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

WindModel::WindModel(const SimulationSettings& s, std::uint64_t seed)
    : mean_(s.wind_mean[0], s.wind_mean[1], s.wind_mean[2]),
      std_(s.wind_gust_std),
      tau_(s.wind_gust_tau),
      rng_(seed, RngStream::wind) {
  settings::validate(s);
  gust_ = rng_.normal3(std_);  // start in the stationary distribution
  force_ = mean_ + gust_;
}

const Vec3& WindModel::advance(double dt) {
  const double a = std::exp(-dt / tau_);
  const double b = std_ * std::sqrt(std::max(0.0, 1.0 - a * a));
  gust_ = a * gust_ + rng_.normal3(b);
  force_ = mean_ + gust_;
  return force_;
}

TruthParams with_mass_mismatch(const TruthParams& nominal, double mismatch) {
  if (!(mismatch > -1.0) || !std::isfinite(mismatch))
    throw InvalidInput(settings::key_of(&SimulationSettings::mass_mismatch), fmt::format("must be > -1, got {}", mismatch));
  TruthParams p = nominal;
  p.mass_vehicle *= 1.0 + mismatch;
  p.mass_load *= 1.0 + mismatch;
  return p;
}

model::State to_model_state(const TruthState& x) {
  using model::Idx;
  model::State s;
  s.segment<3>(Idx::xL) = x.load_position;
  s.segment<3>(Idx::q) = x.cable;
  s.segment<3>(Idx::vL) = x.load_velocity;
  s.segment<3>(Idx::w) = x.cable_rate;
  tilt_from_attitude(x.attitude, s[Idx::roll], s[Idx::pitch]);
  return s;
}

TruthState from_model_state(const model::State& s, double yaw, double cable_length) {
  using model::Idx;
  TruthState x;
  const Vec3 n = s.segment<3>(Idx::q).normalized();
  x.load_position = s.segment<3>(Idx::xL);
  x.load_velocity = s.segment<3>(Idx::vL);
  x.cable = cable_length * n;
  const Vec3 w = s.segment<3>(Idx::w);
  x.cable_rate = w - w.dot(n) * n;
  double roll, pitch;
  zyx_from_tilt(s[Idx::roll], s[Idx::pitch], yaw, roll, pitch);
  x.attitude = quat_from_zyx(roll, pitch, yaw);
  x.body_rate.setZero();
  return x;
}

SensorModel::SensorModel(const SimulationSettings& s, std::uint64_t seed)
    : s_pos_(s.noise_position),
      s_vel_(s.noise_velocity),
      s_att_(s.noise_attitude),
      s_angle_(s.noise_cable_angle),
      s_rate_(s.noise_cable_rate),
      rng_(seed, RngStream::sensor) {
  settings::validate(s);
}

model::State SensorModel::measure(const TruthState& x) {
  using model::Idx;
  model::State s = to_model_state(x);
  // Fixed draw order: x_L, v_L, cable angle (2), cable rate (3), roll~, pitch~.
  s.segment<3>(Idx::xL) += rng_.normal3(s_pos_);
  s.segment<3>(Idx::vL) += rng_.normal3(s_vel_);

  const double l = x.cable.norm();
  const Vec3 n = x.cable / l;
  Vec3 e1, e2;
  tangent_basis(n, e1, e2);
  const double a1 = rng_.normal(s_angle_), a2 = rng_.normal(s_angle_);
  const Vec3 delta = a1 * e1 + a2 * e2;  // rotation vector perpendicular to n
  const double angle = delta.norm();
  Vec3 nm = n;
  if (angle > 0.0) nm = (std::cos(angle) * n + std::sin(angle) * (delta / angle).cross(n)).normalized();
  s.segment<3>(Idx::q) = l * nm;

  const Vec3 w = x.cable_rate + rng_.normal3(s_rate_);
  s.segment<3>(Idx::w) = w - w.dot(nm) * nm;

  s[Idx::roll] += rng_.normal(s_att_);
  s[Idx::pitch] += rng_.normal(s_att_);
  return s;
}

}  // namespace slung::sim
