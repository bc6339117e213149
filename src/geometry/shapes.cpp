// True obstacle geometry: exact Euclidean signed distances and enclosing ellipsoids.
// See include/slung/geometry/shapes.hpp and docs/conventions.md.
#include "slung/geometry/shapes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::geometry {
namespace {

// Plain sqrt of squares: std::hypot is several times slower and the guarded overflow (|v| > 1e150 m)
// cannot occur for validated scenario geometry.
double robust_length(double a, double b) { return std::sqrt(a * a + b * b); }
double robust_length(double a, double b, double c) { return std::sqrt(a * a + b * b + c * c); }

// --- Closest point on an ellipse / ellipsoid -------------------------------------------------
// D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a Hyperellipsoid" (2013).
// Semi-axes sorted e0 >= e1 (>= e2) > 0, query point in the first quadrant/octant (y_i >= 0).
// The closest point x satisfies x_i = r_i y_i / (s + r_i) for the unique root s of
// F(s) = sum (r_i z_i / (s + r_i))^2 - 1 (z_i = y_i / e_i, r_i = (e_i / e_min)^2, r_last = 1) on
// the bracket [z_last - 1, s1] below. F is strictly decreasing and convex there.
// Points on a degenerate coordinate plane (y_i = 0) are handled by the explicit cases, which is
// where the medial axis (several closest points) lives for interior points.
//
// Root finding: Newton on G(s) = (F(s) + 1)^(-1/2) - 1, which has the same root, is increasing
// and concave (a power mean with exponent -2 of the affine (s + r_i) / n_i), and nearly affine when
// one term dominates. From the left end of the bracket (F >= 0) Newton iterates on a concave
// increasing function increase monotonically towards the root without overshooting, so a few
// steps reach full precision. A computed iterate past the root (F < 0) can only come from
// rounding, at convergence. Eberly bisects on F instead: ~100 halvings, up to ~1000 near the surface.
template <int N>
double find_root(const std::array<double, N>& n, const std::array<double, N>& r, double s0, double s1) {
  constexpr int kMaxIter = 100;
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  double s = s0;
  for (int it = 0; it < kMaxIter; ++it) {
    double sum = 0.0, dsum = 0.0;  // sum = F + 1, dsum = -F' / 2
    for (int i = 0; i < N; ++i) {
      const double ratio = n[i] / (s + r[i]);
      sum += ratio * ratio;
      dsum += ratio * ratio / (s + r[i]);
    }
    if (sum <= 1.0) return s;  // at (or, by rounding, just past) the root
    const double inv_sqrt = 1.0 / std::sqrt(sum);
    const double step = (1.0 - inv_sqrt) / (inv_sqrt * inv_sqrt * inv_sqrt * dsum);  // -G / G' > 0
    double next = s + step;
    if (!(next < s1)) next = 0.5 * (s + s1);  // safeguard; not reached in exact arithmetic
    // Converged at the resolution of the smallest denominator s + 1 (= s + r_last).
    if (!(next - s > 2.0 * kEps * std::max(s + 1.0, kEps))) return next;
    s = next;
  }
  return s;
}

double root_2d(double r0, double z0, double z1, double g) {
  const double n0 = r0 * z0;
  const double s0 = z1 - 1.0;
  const double s1 = (g < 0.0 ? 0.0 : robust_length(n0, z1) - 1.0);
  return find_root<2>({n0, z1}, {r0, 1.0}, s0, s1);
}

double root_3d(double r0, double r1, double z0, double z1, double z2, double g) {
  const double n0 = r0 * z0;
  const double n1 = r1 * z1;
  const double s0 = z2 - 1.0;
  const double s1 = (g < 0.0 ? 0.0 : robust_length(n0, n1, z2) - 1.0);
  return find_root<3>({n0, n1, z2}, {r0, r1, 1.0}, s0, s1);
}

// Unsigned distance from (y0, y1) to the ellipse with semi-axes e0 >= e1 > 0; y >= 0.
double ellipse_distance(double e0, double e1, double y0, double y1) {
  if (y1 > 0.0) {
    if (y0 > 0.0) {
      const double z0 = y0 / e0, z1 = y1 / e1;
      const double g = z0 * z0 + z1 * z1 - 1.0;
      if (g == 0.0) return 0.0;
      const double r0 = (e0 / e1) * (e0 / e1);
      const double s = root_2d(r0, z0, z1, g);
      const double x0 = r0 * y0 / (s + r0);
      const double x1 = y1 / (s + 1.0);
      return robust_length(x0 - y0, x1 - y1);
    }
    return std::abs(y1 - e1);
  }
  const double numer0 = e0 * y0;
  const double denom0 = e0 * e0 - e1 * e1;
  if (numer0 < denom0) {
    const double xde0 = numer0 / denom0;
    const double x0 = e0 * xde0;
    const double x1 = e1 * std::sqrt(std::max(0.0, 1.0 - xde0 * xde0));
    return robust_length(x0 - y0, x1);
  }
  return std::abs(y0 - e0);
}

// Unsigned distance from y >= 0 to the ellipsoid with semi-axes e0 >= e1 >= e2 > 0.
double ellipsoid_distance_sorted(double e0, double e1, double e2, double y0, double y1, double y2) {
  if (y2 > 0.0) {
    if (y1 > 0.0) {
      if (y0 > 0.0) {
        const double z0 = y0 / e0, z1 = y1 / e1, z2 = y2 / e2;
        const double g = z0 * z0 + z1 * z1 + z2 * z2 - 1.0;
        if (g == 0.0) return 0.0;
        const double r0 = (e0 / e2) * (e0 / e2);
        const double r1 = (e1 / e2) * (e1 / e2);
        const double s = root_3d(r0, r1, z0, z1, z2, g);
        const double x0 = r0 * y0 / (s + r0);
        const double x1 = r1 * y1 / (s + r1);
        const double x2 = y2 / (s + 1.0);
        return robust_length(x0 - y0, x1 - y1, x2 - y2);
      }
      return ellipse_distance(e1, e2, y1, y2);  // x0 = 0
    }
    if (y0 > 0.0) return ellipse_distance(e0, e2, y0, y2);  // x1 = 0
    return std::abs(y2 - e2);                               // on the e2 axis
  }
  // y2 == 0: the closest point may leave the plane (interior points near the medial disc).
  const double denom0 = e0 * e0 - e2 * e2;
  const double denom1 = e1 * e1 - e2 * e2;
  const double numer0 = e0 * y0;
  const double numer1 = e1 * y1;
  if (numer0 < denom0 && numer1 < denom1) {
    const double xde0 = numer0 / denom0;
    const double xde1 = numer1 / denom1;
    const double discr = 1.0 - xde0 * xde0 - xde1 * xde1;
    if (discr > 0.0) {
      const double x0 = e0 * xde0, x1 = e1 * xde1, x2 = e2 * std::sqrt(discr);
      return robust_length(x0 - y0, x1 - y1, x2);
    }
  }
  return ellipse_distance(e0, e1, y0, y1);  // x2 = 0
}

double ellipsoid_signed_distance(const Obstacle& ob, const Vec3& p) {
  // Local frame: rotate the offset by -yaw about z.
  const double c = std::cos(ob.yaw), s = std::sin(ob.yaw);
  const Vec3 d = p - ob.center;
  const Vec3 y(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Vec3& e = ob.semi_axes;
  // Sort axes descending, carrying |y| along.
  std::array<int, 3> idx{0, 1, 2};
  if (e[idx[0]] < e[idx[1]]) std::swap(idx[0], idx[1]);
  if (e[idx[1]] < e[idx[2]]) std::swap(idx[1], idx[2]);
  if (e[idx[0]] < e[idx[1]]) std::swap(idx[0], idx[1]);
  const double dist = ellipsoid_distance_sorted(e[idx[0]], e[idx[1]], e[idx[2]], std::abs(y[idx[0]]),
                                                std::abs(y[idx[1]]), std::abs(y[idx[2]]));
  const double level = (y.array() / e.array()).square().sum();
  return level < 1.0 ? -dist : dist;
}

// Signed distance given per-axis "outside amounts" q_i = max(lo_i - x_i, x_i - hi_i) of an
// intersection of slabs (box, or disc x slab for the cylinder): exact for such convex sets.
template <int N>
double slab_signed_distance(const std::array<double, N>& q) {
  double outside2 = 0.0, inside = -std::numeric_limits<double>::infinity();
  for (double qi : q) {
    if (qi > 0.0) outside2 += qi * qi;
    inside = std::max(inside, qi);
  }
  return outside2 > 0.0 ? std::sqrt(outside2) : std::min(inside, 0.0);
}

}  // namespace

double signed_distance(const Obstacle& ob, const Vec3& p) {
  switch (ob.shape) {
    case Obstacle::Shape::Ellipsoid:
      return ellipsoid_signed_distance(ob, p);
    case Obstacle::Shape::Box: {
      std::array<double, 3> q{};
      for (int i = 0; i < 3; ++i) q[i] = std::max(ob.min[i] - p[i], p[i] - ob.max[i]);
      return slab_signed_distance<3>(q);
    }
    case Obstacle::Shape::Cylinder: {
      // Vertical cylinder = disc(center.xy, radius) x [z_min, z_max]; works with infinite z bounds.
      const double dr = std::hypot(p.x() - ob.center.x(), p.y() - ob.center.y()) - ob.radius;
      const double dz = std::max(ob.z_min - p.z(), p.z() - ob.z_max);
      return slab_signed_distance<2>({dr, dz});
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

bool contains(const Obstacle& ob, const Vec3& p) {
  switch (ob.shape) {
    case Obstacle::Shape::Ellipsoid: {
      const double c = std::cos(ob.yaw), s = std::sin(ob.yaw);
      const Vec3 d = p - ob.center;
      const Vec3 y(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
      return (y.array() / ob.semi_axes.array()).square().sum() <= 1.0;
    }
    case Obstacle::Shape::Box:
      return (p.array() >= ob.min.array()).all() && (p.array() <= ob.max.array()).all();
    case Obstacle::Shape::Cylinder:
      return std::hypot(p.x() - ob.center.x(), p.y() - ob.center.y()) <= ob.radius && p.z() >= ob.z_min &&
             p.z() <= ob.z_max;
  }
  return false;
}

double segment_signed_distance(const Obstacle& ob, const Vec3& a, const Vec3& b, double step) {
  if (!(step > 0.0) || !std::isfinite(step)) {
    throw InvalidInput("step", fmt::format("must be a finite number > 0, got {}", step));
  }
  if (!a.allFinite() || !b.allFinite()) {
    throw InvalidInput("segment", "endpoints must be finite");
  }
  // The signed distance of a convex set is convex along the segment, so the minimiser lies
  // between the neighbours of the best sample whatever the spacing: capping the sample count
  // (absurdly long segments) keeps the result exact.
  constexpr double kMaxSamples = 1e6;
  const double len = (b - a).norm();
  const int n = static_cast<int>(std::clamp(std::ceil(len / step), 1.0, kMaxSamples));
  auto f = [&](double t) { return signed_distance(ob, a + t * (b - a)); };
  int best = 0;
  double best_d = f(0.0);
  for (int i = 1; i <= n; ++i) {
    const double d = f(static_cast<double>(i) / n);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  // Golden-section search on the bracket around the best sample (unimodal there, see above).
  double lo = static_cast<double>(std::max(0, best - 1)) / n;
  double hi = static_cast<double>(std::min(n, best + 1)) / n;
  constexpr double kInvPhi = 0.6180339887498949;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 60 && hi - lo > 1e-12; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = f(x2);
    }
  }
  return std::min({best_d, f1, f2});
}

Ellipsoid enclosing_ellipsoid(const Obstacle& ob, double z_lo, double z_hi) {
  Ellipsoid el;
  switch (ob.shape) {
    case Obstacle::Shape::Ellipsoid: {
      const Mat3 R = Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()).toRotationMatrix();
      el.center = ob.center;
      el.shape = R * ob.semi_axes.array().square().matrix().asDiagonal() * R.transpose();
      break;
    }
    case Obstacle::Shape::Box: {
      // Minimum-volume enclosing ellipsoid of a box: same centre, semi-axes sqrt(3) * half extents.
      // The box is first cut to the slab [z_lo, z_hi] the system flies in (when it reaches into it):
      // a 10^6 m tall box would otherwise give an ellipsoid whose 1/a^2 is lost in rounding.
      Vec3 bmin = ob.min, bmax = ob.max;
      if (std::isfinite(z_lo) && std::isfinite(z_hi) && std::max(bmin.z(), z_lo) < std::min(bmax.z(), z_hi)) {
        bmin.z() = std::max(bmin.z(), z_lo);
        bmax.z() = std::min(bmax.z(), z_hi);
      }
      const Vec3 half = 0.5 * (bmax - bmin);
      el.center = 0.5 * (bmin + bmax);
      el.shape = (3.0 * half.array().square()).matrix().asDiagonal();
      break;
    }
    case Obstacle::Shape::Cylinder: {
      // Unbounded ends (|z| >= 1e8 or infinite, see Obstacle defaults) are clipped to [z_lo, z_hi].
      constexpr double kUnbounded = 1e8;
      double lo = (!std::isfinite(ob.z_min) || ob.z_min <= -kUnbounded) ? z_lo : ob.z_min;
      double hi = (!std::isfinite(ob.z_max) || ob.z_max >= kUnbounded) ? z_hi : ob.z_max;
      // Bounded ends beyond the slab are cut to it too (see Box).
      if (std::isfinite(z_lo) && std::isfinite(z_hi) && std::max(lo, z_lo) < std::min(hi, z_hi)) {
        lo = std::max(lo, z_lo);
        hi = std::min(hi, z_hi);
      }
      if (!(lo < hi) || !std::isfinite(lo) || !std::isfinite(hi)) {
        throw InvalidInput("z_lo", fmt::format("cylinder z range after clipping is empty or unbounded: [{}, {}]",
                                               lo, hi));
      }
      // Minimum-volume enclosing ellipsoid of a cylinder: radius * sqrt(3/2), half-height * sqrt(3).
      const double hh = 0.5 * (hi - lo);
      el.center = Vec3(ob.center.x(), ob.center.y(), 0.5 * (lo + hi));
      el.shape = Vec3(1.5 * ob.radius * ob.radius, 1.5 * ob.radius * ob.radius, 3.0 * hh * hh).asDiagonal();
      break;
    }
  }
  return el;
}

}  // namespace slung::geometry
