// Multirotor rigid body; derivation in docs/truth_model.md.
#include "slung/sim/multirotor_body.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::sim {

MultirotorBody::MultirotorBody(double mass, const Vec3& inertia_diag, double gravity)
    : mass_(mass), inertia_(inertia_diag), gravity_(gravity) {
  if (!(mass > 0.0) || !std::isfinite(mass))
    throw InvalidInput("vehicle.mass", fmt::format("must be positive and finite, got {}", mass));
  for (int i = 0; i < 3; ++i)
    if (!(inertia_diag[i] > 0.0) || !std::isfinite(inertia_diag[i]))
      throw InvalidInput(fmt::format("vehicle.inertia[{}]", i),
                         fmt::format("must be positive and finite, got {}", inertia_diag[i]));
  if (!(gravity >= 0.0) || !std::isfinite(gravity))
    throw InvalidInput("gravity", fmt::format("must be non-negative and finite, got {}", gravity));
}

Vec3 MultirotorBody::body_z(const Quat& a) {
  // Third column of R(q) / |q|^2 (exact for unit q, scale-free otherwise).
  const double w = a.w(), x = a.x(), y = a.y(), z = a.z();
  const double s = 1.0 / (w * w + x * x + y * y + z * z);
  return Vec3(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z) * s;
}

Vec4 MultirotorBody::quaternion_rate(const Quat& a, const Vec3& om) {
  const double w = a.w(), x = a.x(), y = a.y(), z = a.z();
  const double p = om.x(), q = om.y(), r = om.z();
  // 1/2 [ -v.Omega ; w Omega + v x Omega ], v = (x, y, z).
  return 0.5 * Vec4(-(x * p + y * q + z * r), w * p + y * r - z * q, w * q + z * p - x * r,
                    w * r + x * q - y * p);
}

Vec3 MultirotorBody::angular_acceleration(const Vec3& om, const Vec3& moment) const {
  const Vec3 j_om = inertia_.cwiseProduct(om);
  return (moment - om.cross(j_om)).cwiseQuotient(inertia_);
}

RigidBodyDerivative MultirotorBody::derivative(const RigidBodyState& x, const Actuation& u,
                                               const Vec3& external_force) const {
  RigidBodyDerivative d;
  d.velocity = x.velocity;
  d.acceleration = (thrust_vector(x.attitude, u.thrust) + external_force) / mass_ - gravity_ * Vec3::UnitZ();
  d.attitude_rate = quaternion_rate(x.attitude, x.body_rate);
  d.angular_acceleration = angular_acceleration(x.body_rate, u.moment);
  return d;
}

double MultirotorBody::rotational_energy(const Vec3& om) const {
  return 0.5 * om.dot(inertia_.cwiseProduct(om));
}

Quat quat_from_zyx(double roll, double pitch, double yaw) {
  const double cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
  const double cp = std::cos(0.5 * pitch), sp = std::sin(0.5 * pitch);
  const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw);
  // qz(yaw) * qy(pitch) * qx(roll)
  return Quat(cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr,
              sy * cp * cr - cy * sp * sr);
}

Vec3 zyx_from_quat(const Quat& a) {
  const Mat3 R = a.normalized().toRotationMatrix();
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double pitch = -std::asin(std::clamp(R(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Vec3(roll, pitch, yaw);
}

Vec3 tilt_direction(double roll_t, double pitch_t) {
  const double cr = std::cos(roll_t);
  return Vec3(std::sin(pitch_t) * cr, -std::sin(roll_t), std::cos(pitch_t) * cr);
}

void tilt_from_direction(const Vec3& n, double& roll_t, double& pitch_t) {
  const Vec3 u = n.normalized();
  roll_t = -std::asin(std::clamp(u.y(), -1.0, 1.0));
  pitch_t = std::atan2(u.x(), u.z());
}

void tilt_from_attitude(const Quat& attitude, double& roll_t, double& pitch_t) {
  tilt_from_direction(MultirotorBody::body_z(attitude), roll_t, pitch_t);
}

void zyx_from_tilt(double roll_t, double pitch_t, double yaw, double& roll, double& pitch) {
  const Vec3 n = tilt_direction(roll_t, pitch_t);
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Vec3 m(c * n.x() + s * n.y(), -s * n.x() + c * n.y(), n.z());  // Rz(-yaw) n
  tilt_from_direction(m, roll, pitch);
}

}  // namespace slung::sim
