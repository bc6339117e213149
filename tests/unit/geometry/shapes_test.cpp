// Signed distances checked against an independent brute-force minimisation over sampled surface
// patches (not against the closed forms used in src/geometry/shapes.cpp), sign against contains(),
// and the enclosing ellipsoids against sampled obstacle points.
#include "slung/geometry/shapes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "slung/core/error.hpp"

namespace slung::geometry {
namespace {

using std::numbers::pi;

// A surface patch parametrised over [0, 1]^2.
using Patch = std::function<Vec3(double, double)>;

// Unsigned distance from p to the union of patches: coarse grid, then repeated local refinement
// around the best few coarse samples. An upper bound that converges to the true distance.
double brute_distance(const std::vector<Patch>& patches, const Vec3& p) {
  constexpr int kCoarse = 80, kFine = 16, kLevels = 9, kSeeds = 4;
  double best = std::numeric_limits<double>::infinity();
  for (const Patch& patch : patches) {
    struct Sample {
      double d, u, v;
    };
    std::vector<Sample> coarse;
    coarse.reserve((kCoarse + 1) * (kCoarse + 1));
    for (int i = 0; i <= kCoarse; ++i)
      for (int j = 0; j <= kCoarse; ++j) {
        const double u = double(i) / kCoarse, v = double(j) / kCoarse;
        coarse.push_back({(patch(u, v) - p).norm(), u, v});
      }
    std::partial_sort(coarse.begin(), coarse.begin() + kSeeds, coarse.end(),
                      [](const Sample& a, const Sample& b) { return a.d < b.d; });
    for (int s = 0; s < kSeeds; ++s) {
      Sample c = coarse[s];
      double half = 1.5 / kCoarse;
      for (int level = 0; level < kLevels; ++level) {
        Sample next = c;
        for (int i = 0; i <= kFine; ++i)
          for (int j = 0; j <= kFine; ++j) {
            const double u = std::clamp(c.u - half + 2 * half * i / kFine, 0.0, 1.0);
            const double v = std::clamp(c.v - half + 2 * half * j / kFine, 0.0, 1.0);
            const double d = (patch(u, v) - p).norm();
            if (d < next.d) next = {d, u, v};
          }
        c = next;
        half *= 4.0 / kFine;
      }
      best = std::min(best, c.d);
    }
  }
  return best;
}

Obstacle make_ellipsoid(Vec3 c, Vec3 e, double yaw) {
  Obstacle ob;
  ob.shape = Obstacle::Shape::Ellipsoid;
  ob.center = c;
  ob.semi_axes = e;
  ob.yaw = yaw;
  return ob;
}
Obstacle make_box(Vec3 lo, Vec3 hi) {
  Obstacle ob;
  ob.shape = Obstacle::Shape::Box;
  ob.min = lo;
  ob.max = hi;
  return ob;
}
Obstacle make_cylinder(double x, double y, double r, double zlo, double zhi) {
  Obstacle ob;
  ob.shape = Obstacle::Shape::Cylinder;
  ob.center = Vec3(x, y, 0);
  ob.radius = r;
  ob.z_min = zlo;
  ob.z_max = zhi;
  return ob;
}

std::vector<Patch> ellipsoid_patches(const Obstacle& ob) {
  return {[ob](double u, double v) {
    const double th = pi * u, ph = 2 * pi * v;
    const Vec3 local(ob.semi_axes.x() * std::sin(th) * std::cos(ph), ob.semi_axes.y() * std::sin(th) * std::sin(ph),
                     ob.semi_axes.z() * std::cos(th));
    return Vec3(ob.center + Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()) * local);
  }};
}

std::vector<Patch> box_patches(const Obstacle& ob) {
  std::vector<Patch> faces;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      faces.push_back([ob, axis, side](double u, double v) {
        Vec3 q;
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        q[axis] = side ? ob.max[axis] : ob.min[axis];
        q[a1] = ob.min[a1] + u * (ob.max[a1] - ob.min[a1]);
        q[a2] = ob.min[a2] + v * (ob.max[a2] - ob.min[a2]);
        return q;
      });
  return faces;
}

// Side and caps of the cylinder restricted to z in [zlo, zhi] (for unbounded cylinders pass a
// window around the query point; caps are then omitted).
std::vector<Patch> cylinder_patches(const Obstacle& ob, double zlo, double zhi, bool caps) {
  std::vector<Patch> out;
  out.push_back([=](double u, double v) {
    const double a = 2 * pi * u;
    return Vec3(ob.center.x() + ob.radius * std::cos(a), ob.center.y() + ob.radius * std::sin(a), zlo + v * (zhi - zlo));
  });
  if (caps)
    for (double z : {zlo, zhi})
      out.push_back([=](double u, double v) {
        const double a = 2 * pi * u, r = ob.radius * v;
        return Vec3(ob.center.x() + r * std::cos(a), ob.center.y() + r * std::sin(a), z);
      });
  return out;
}

constexpr double kTol = 1e-6;  // [m] brute force converges to ~1e-8

void expect_matches_brute(const Obstacle& ob, const std::vector<Patch>& patches, const Vec3& p) {
  const double sd = signed_distance(ob, p);
  const double brute = brute_distance(patches, p);
  // The brute force is an upper bound of the true distance: it may only be slightly larger.
  EXPECT_NEAR(std::abs(sd), brute, kTol) << "p = " << p.transpose();
  EXPECT_EQ(sd < 0.0, contains(ob, p) && brute > kTol) << "p = " << p.transpose() << " sd = " << sd;
}

TEST(SignedDistance, SphereIsCentreDistanceMinusRadius) {
  const Obstacle ob = make_ellipsoid(Vec3(1, -2, 3), Vec3(0.7, 0.7, 0.7), 0.4);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int k = 0; k < 200; ++k) {
    const Vec3 p = ob.center + Vec3(U(rng), U(rng), U(rng));
    EXPECT_NEAR(signed_distance(ob, p), (p - ob.center).norm() - 0.7, 1e-12);
  }
  EXPECT_NEAR(signed_distance(ob, ob.center), -0.7, 1e-12);
}

TEST(SignedDistance, EllipsoidMatchesBruteForceInsideAndOutside) {
  const Obstacle ob = make_ellipsoid(Vec3(3, 0.5, 2.6), Vec3(0.6, 2.5, 0.3), 0.7);
  const auto patches = ellipsoid_patches(ob);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.3, 1.3);
  int inside = 0;
  for (int k = 0; k < 60; ++k) {
    const Vec3 local(U(rng) * 0.6, U(rng) * 2.5, U(rng) * 0.3);
    const Vec3 p = ob.center + Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()) * local;
    inside += contains(ob, p);
    expect_matches_brute(ob, patches, p);
  }
  EXPECT_GE(inside, 5);  // the sample really covers both sides
  EXPECT_LE(inside, 55);
}

TEST(SignedDistance, EllipsoidAlongTheNormalIsExact) {
  // p = x + d n with x on the surface and n its outward normal: the closest point is x for every
  // d > 0, and for -rho_min < d < 0 (rho_min = e_min^2 / e_max, the smallest radius of curvature).
  // An exact reference at any scale, from 1e-9 m to 1e3 m.
  const Obstacle ob = make_ellipsoid(Vec3(-1, 2, 0.5), Vec3(0.2, 2.5, 0.3), 0.9);
  const double rho_min = 0.2 * 0.2 / 2.5;
  const Mat3 R = Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()).toRotationMatrix();
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < 2000; ++k) {
    const double th = std::acos(2 * U(rng) - 1), ph = 2 * pi * U(rng);
    const Vec3 local(0.2 * std::sin(th) * std::cos(ph), 2.5 * std::sin(th) * std::sin(ph), 0.3 * std::cos(th));
    const Vec3 normal_local = local.cwiseQuotient(ob.semi_axes.cwiseProduct(ob.semi_axes)).normalized();
    const Vec3 x = ob.center + R * local, n = R * normal_local;
    for (double d : {1e-9, 1e-4, 0.3, 7.0, 1e3, -1e-9, -0.5 * rho_min, -0.99 * rho_min}) {
      EXPECT_NEAR(signed_distance(ob, x + d * n), d, 1e-12 * (1 + std::abs(d))) << "d = " << d;
    }
  }
}

TEST(SignedDistance, EllipsoidDegenerateCoordinatePlanes) {
  // Points on the local coordinate planes and axes exercise the medial-axis branches.
  const Obstacle ob = make_ellipsoid(Vec3(0, 0, 0), Vec3(3, 2, 1), 0.0);
  const auto patches = ellipsoid_patches(ob);
  for (const Vec3& p : {Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(2.0, 0.3, 0), Vec3(0, 1.5, 0), Vec3(0, 0, 0.4),
                        Vec3(0, 0, 2), Vec3(4, 0, 0), Vec3(0, 3, 0), Vec3(1, 0, 0.5), Vec3(0, 1, 0.5),
                        Vec3(2.9, 0, 0), Vec3(-1.2, -0.4, 0), Vec3(5, 5, 0)}) {
    expect_matches_brute(ob, patches, p);
  }
  EXPECT_NEAR(signed_distance(ob, Vec3::Zero()), -1.0, 1e-12);  // nearest along the smallest axis
  // Equal axes (a spheroid) must not divide by zero.
  const Obstacle sph = make_ellipsoid(Vec3(0, 0, 0), Vec3(1, 1, 0.5), 0.3);
  for (const Vec3& p : {Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(2, 0, 0), Vec3(0.2, 0.1, 0.3)}) {
    expect_matches_brute(sph, ellipsoid_patches(sph), p);
  }
}

TEST(SignedDistance, BoxMatchesBruteForce) {
  const Obstacle ob = make_box(Vec3(-1, 0, 0.5), Vec3(2, 0.4, 3));
  const auto patches = box_patches(ob);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> Ux(-2.5, 3.5), Uy(-1, 1.4), Uz(-0.5, 4);
  int inside = 0;
  for (int k = 0; k < 60; ++k) {
    const Vec3 p(Ux(rng), Uy(rng), Uz(rng));
    inside += contains(ob, p);
    expect_matches_brute(ob, patches, p);
  }
  EXPECT_GE(inside, 2);
  EXPECT_NEAR(signed_distance(ob, Vec3(3, 1.4, 4)), std::sqrt(1 + 1 + 1), 1e-12);  // corner region
}

TEST(SignedDistance, FiniteCylinderMatchesBruteForce) {
  const Obstacle ob = make_cylinder(1, 2, 0.4, 0.5, 3);
  const auto patches = cylinder_patches(ob, 0.5, 3, true);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> Ux(0, 2), Uy(1, 3), Uz(-0.5, 4);
  int inside = 0;
  for (int k = 0; k < 60; ++k) {
    const Vec3 p(Ux(rng), Uy(rng), Uz(rng));
    inside += contains(ob, p);
    expect_matches_brute(ob, patches, p);
  }
  EXPECT_GT(inside, 3);
  // Next to the rim: distance to the circular edge, not to either plane.
  EXPECT_NEAR(signed_distance(ob, Vec3(1 + 0.4 + 0.3, 2, 3 + 0.4)), 0.5, 1e-12);
}

TEST(SignedDistance, UnboundedCylinderIgnoresHeight) {
  const Obstacle ob = make_cylinder(0, 0, 0.5, -1e9, 1e9);
  const Obstacle inf = make_cylinder(0, 0, 0.5, -std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::infinity());
  for (const Vec3& p : {Vec3(1, 0, 100), Vec3(0.1, 0.2, -50), Vec3(0, 0, 0), Vec3(-0.3, 0.6, 1)}) {
    const auto patches = cylinder_patches(ob, p.z() - 2, p.z() + 2, false);
    expect_matches_brute(ob, patches, p);
    EXPECT_NEAR(signed_distance(inf, p), signed_distance(ob, p), 1e-12);
  }
}

TEST(SignedDistance, ContainsAgreesWithSign) {
  const std::vector<Obstacle> obs = {make_ellipsoid(Vec3(0, 0, 1), Vec3(1, 0.5, 0.8), 1.1),
                                     make_box(Vec3(-1, -1, 0), Vec3(1, 0.5, 1.5)),
                                     make_cylinder(0.2, -0.1, 0.7, 0.3, 1.7)};
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(-1.5, 2.0);
  for (const Obstacle& ob : obs) {
    for (int k = 0; k < 2000; ++k) {
      const Vec3 p(U(rng), U(rng), U(rng));
      const double sd = signed_distance(ob, p);
      if (std::abs(sd) > 1e-12) {
        EXPECT_EQ(sd < 0, contains(ob, p)) << p.transpose();
      }
    }
  }
}

TEST(SegmentSignedDistance, SphereMatchesPointToSegmentDistance) {
  const Obstacle ob = make_ellipsoid(Vec3(0, 0, 0), Vec3(0.5, 0.5, 0.5), 0);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int k = 0; k < 100; ++k) {
    const Vec3 a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng));
    const double t = std::clamp((-a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const double expected = (a + t * (b - a)).norm() - 0.5;
    EXPECT_NEAR(segment_signed_distance(ob, a, b, 0.05), expected, 1e-9);
  }
}

TEST(SegmentSignedDistance, MatchesDenseSamplingAndDetectsPiercing) {
  const Obstacle box = make_box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const Obstacle cyl = make_cylinder(3, 0, 0.4, 0, 2);
  const Obstacle ell = make_ellipsoid(Vec3(0, 3, 1), Vec3(0.3, 1.0, 0.6), 0.5);
  struct Case {
    const Obstacle* ob;
    Vec3 a, b;
  };
  const std::vector<Case> cases = {{&box, Vec3(-1, 0.5, 2), Vec3(2, 0.5, 1.3)}, {&box, Vec3(-1, 0.5, 0.5), Vec3(2, 0.5, 0.5)},
                                   {&cyl, Vec3(2, -1, 2.5), Vec3(4, 1, 2.2)},   {&cyl, Vec3(2, -1, 1), Vec3(4, 1, 1)},
                                   {&ell, Vec3(-1, 2, 0), Vec3(1, 4, 2)},       {&ell, Vec3(1, 3, 1), Vec3(1, 3, 3)}};
  for (const Case& c : cases) {
    double dense = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 200000; ++i) dense = std::min(dense, signed_distance(*c.ob, c.a + (i / 200000.0) * (c.b - c.a)));
    const double d = segment_signed_distance(*c.ob, c.a, c.b, 0.01);
    EXPECT_LE(d, dense + 1e-12);  // refinement can only improve on a sample
    EXPECT_NEAR(d, dense, 1e-7);
  }
  EXPECT_LT(segment_signed_distance(box, Vec3(-1, 0.5, 0.5), Vec3(2, 0.5, 0.5)), 0.0);
  EXPECT_NEAR(segment_signed_distance(box, Vec3(-1, 0.5, 0.5), Vec3(2, 0.5, 0.5)), -0.5, 1e-9);
  // Degenerate segment = point.
  EXPECT_NEAR(segment_signed_distance(box, Vec3(2, 0.5, 0.5), Vec3(2, 0.5, 0.5)), 1.0, 1e-12);
  EXPECT_THROW(segment_signed_distance(box, Vec3(0, 0, 0), Vec3(1, 1, 1), 0.0), InvalidInput);
}

// Level of x in E(c, Q): <= 1 inside.
double level(const Ellipsoid& el, const Vec3& x) { return (x - el.center).dot(el.shape.ldlt().solve(x - el.center)); }

TEST(EnclosingEllipsoid, EllipsoidIsExact) {
  const Obstacle ob = make_ellipsoid(Vec3(1, 2, 3), Vec3(0.2, 2.5, 0.3), 0.6);
  const Ellipsoid el = enclosing_ellipsoid(ob, 0, 10);
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) EXPECT_NEAR(level(el, ellipsoid_patches(ob)[0](i / 20.0, j / 20.0)), 1.0, 1e-9);
}

TEST(EnclosingEllipsoid, ContainsSampledBoxAndCylinderPoints) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> U(0, 1);
  const Obstacle box = make_box(Vec3(-1, 0, 0.5), Vec3(2, 0.4, 3));
  const Ellipsoid eb = enclosing_ellipsoid(box, 0, 10);
  for (int k = 0; k < 5000; ++k) {
    const Vec3 p = box.min + Vec3(U(rng), U(rng), U(rng)).cwiseProduct(box.max - box.min);
    EXPECT_LE(level(eb, p), 1.0 + 1e-12);
  }
  for (int c = 0; c < 8; ++c) {  // corners touch the boundary: the ellipsoid is tight
    const Vec3 corner((c & 1) ? box.max.x() : box.min.x(), (c & 2) ? box.max.y() : box.min.y(),
                      (c & 4) ? box.max.z() : box.min.z());
    EXPECT_NEAR(level(eb, corner), 1.0, 1e-12);
  }

  const Obstacle cyl = make_cylinder(1, 2, 0.4, 0.5, 3);
  const Ellipsoid ec = enclosing_ellipsoid(cyl, 0, 10);
  for (const Patch& patch : cylinder_patches(cyl, 0.5, 3, true))
    for (int k = 0; k < 2000; ++k) EXPECT_LE(level(ec, patch(U(rng), U(rng))), 1.0 + 1e-12);
  EXPECT_NEAR(level(ec, Vec3(1.4, 2, 3)), 1.0, 1e-12);  // rim touches

  // Unbounded cylinder: clipped to [z_lo, z_hi].
  const Obstacle tall = make_cylinder(0, 0, 0.3, -1e9, 1e9);
  const Ellipsoid et = enclosing_ellipsoid(tall, 0, 4);
  EXPECT_NEAR(et.center.z(), 2.0, 1e-12);
  for (const Patch& patch : cylinder_patches(tall, 0, 4, true))
    for (int k = 0; k < 2000; ++k) EXPECT_LE(level(et, patch(U(rng), U(rng))), 1.0 + 1e-12);
  // Half-bounded: the finite end is kept.
  const Ellipsoid eh = enclosing_ellipsoid(make_cylinder(0, 0, 0.3, -1e9, 1.0), 0, 4);
  EXPECT_NEAR(eh.center.z(), 0.5, 1e-12);
  EXPECT_THROW(enclosing_ellipsoid(tall, 4, 4), InvalidInput);
}

}  // namespace
}  // namespace slung::geometry
