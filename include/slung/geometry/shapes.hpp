#pragma once
// True obstacle geometry (boxes, vertical cylinders, ellipsoids) for collision checks and metrics,
// and the enclosing ellipsoids the single-vehicle planner uses. Conventions: docs/conventions.md.
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::geometry {

/// E(p, Q) = { p + Q^(1/2) v : |v| <= 1 }, seed (2.16); Q symmetric positive definite.
struct Ellipsoid {
  Vec3 center = Vec3::Zero();
  Mat3 shape = Mat3::Identity();  // Q [m^2]
};

/// Euclidean signed distance from point p to the obstacle surface: > 0 outside, < 0 inside. [m]
double signed_distance(const Obstacle& ob, const Vec3& p);

/// True when p lies inside or on the obstacle.
bool contains(const Obstacle& ob, const Vec3& p);

/// Minimum signed distance of the segment [a, b] to the obstacle, sampled densely
/// (spacing <= `step`) and refined; < 0 means the segment enters the obstacle. [m]
double segment_signed_distance(const Obstacle& ob, const Vec3& a, const Vec3& b, double step = 0.01);

/// Ellipsoid that encloses the obstacle (exact for an ellipsoid; minimum-volume axis-aligned
/// for a box: semi-axes = sqrt(3) * half extents; for a cylinder: radius * sqrt(3/2) and
/// half-height * sqrt(3); an unbounded cylinder is first clipped to `z_lo`..`z_hi`).
Ellipsoid enclosing_ellipsoid(const Obstacle& ob, double z_lo, double z_hi);

}  // namespace slung::geometry
