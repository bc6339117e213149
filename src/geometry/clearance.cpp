#include "slung/geometry/clearance.hpp"

#include <algorithm>
#include <cmath>

#include "slung/geometry/shapes.hpp"

namespace slung::geometry {

ClearanceChecker::ClearanceChecker(const Scenario& sc) : sc_(sc) {
  const double rho = 0.5 * std::sqrt(3.0) * sc.vehicle.radius, eta = 0.25 * sc.vehicle.height;
  for (double z : {-eta, eta}) {
    body_points_.emplace_back(0, 0, z);
    for (int ring = 1; ring <= 2; ++ring) {
      const int n = ring == 1 ? 8 : 24;
      const double r = rho * ring / 2.0;
      for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        body_points_.emplace_back(r * std::cos(a), r * std::sin(a), z);
      }
    }
  }
}

Clearance ClearanceChecker::obstacles(const Vec3& load, const Vec3& vehicle, const Quat& att,
                                      double* per_obstacle) const {
  Clearance c;
  const Mat3 R = att.toRotationMatrix();
  for (std::size_t i = 0; i < sc_.obstacles.size(); ++i) {
    const Obstacle& ob = sc_.obstacles[i];
    double dv = 1e9;
    for (const Vec3& p : body_points_) dv = std::min(dv, signed_distance(ob, vehicle + R * p));
    const double dc = segment_signed_distance(ob, load, vehicle, 0.01);
    const double dl = signed_distance(ob, load) - sc_.load.radius;
    c.vehicle = std::min(c.vehicle, dv);
    c.cable = std::min(c.cable, dc);
    c.load = std::min(c.load, dl);
    if (per_obstacle) {
      per_obstacle[3 * i] = dv;
      per_obstacle[3 * i + 1] = dc;
      per_obstacle[3 * i + 2] = dl;
    }
  }
  return c;
}

double ClearanceChecker::floor_clearance(const Vec3& load, const Vec3& vehicle, const Quat& att) const {
  const Mat3 R = att.toRotationMatrix();
  double zmin = load.z() - sc_.load.radius;
  for (const Vec3& p : body_points_) zmin = std::min(zmin, (vehicle + R * p).z());
  return zmin - sc_.world.floor_z();
}

}  // namespace slung::geometry
