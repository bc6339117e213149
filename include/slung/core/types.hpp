#pragma once
// Basic fixed-size types and physical constants. Conventions: docs/conventions.md
// (world frame z up, SI units, quaternions stored w,x,y,z).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace slung {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kDefaultGravity = 9.81;  // [m/s^2]

}  // namespace slung
