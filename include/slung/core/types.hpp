#pragma once
// Basic fixed-size types and physical constants. Conventions: docs/conventions.md
// (world frame z up, SI units, quaternions stored w,x,y,z).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>
#include <numbers>

namespace slung {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kDefaultGravity = 9.81;  // [m/s^2]
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// The cross-product matrix: skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace slung
