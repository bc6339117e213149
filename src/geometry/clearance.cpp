#include "slung/geometry/clearance.hpp"

#include <algorithm>
#include <cmath>

#include "slung/geometry/shapes.hpp"
#include "slung/map/point_map.hpp"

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
  for (const Vec3& p : body_points_) body_reach_ = std::max(body_reach_, p.norm());
}

void ClearanceChecker::one(const Obstacle& ob, const Vec3& load, const Vec3& vehicle, const Mat3& R, double out[3]) const {
  double dv = 1e9;
  for (const Vec3& p : body_points_) dv = std::min(dv, signed_distance(ob, vehicle + R * p));
  out[0] = dv;
  out[1] = segment_signed_distance(ob, load, vehicle, 0.01);
  out[2] = signed_distance(ob, load) - sc_.load.radius;
}

Clearance ClearanceChecker::map(const Vec3& load, const Vec3& vehicle, const Quat& att) const {
  Clearance c;
  if (!sc_.point_map) return c;
  const map::PointMap& m = *sc_.point_map;
  const Mat3 R = att.toRotationMatrix();
  for (const Vec3& p : body_points_) c.vehicle = std::min(c.vehicle, m.distance(vehicle + R * p));
  c.cable = m.segment_distance(load, vehicle);
  c.load = m.distance(load) - sc_.load.radius;
  return c;
}

Clearance ClearanceChecker::obstacles(const Vec3& load, const Vec3& vehicle, const Quat& att,
                                      double* per_obstacle) const {
  Clearance c = map(load, vehicle, att);
  const Mat3 R = att.toRotationMatrix();
  for (std::size_t i = 0; i < sc_.obstacles.size(); ++i) {
    double d[3];
    one(sc_.obstacles[i], load, vehicle, R, d);
    c.vehicle = std::min(c.vehicle, d[0]);
    c.cable = std::min(c.cable, d[1]);
    c.load = std::min(c.load, d[2]);
    if (per_obstacle) std::copy(d, d + 3, per_obstacle + 3 * i);
  }
  return c;
}

Clearance ClearanceChecker::trajectory(const std::vector<Vec3>& load, const std::vector<Vec3>& vehicle,
                                       const std::vector<Quat>& attitude, std::vector<double>& worst) const {
  const std::size_t n = load.size(), n_obs = sc_.obstacles.size();
  worst.assign(3 * n_obs, 1e9);
  Clearance c;
  std::vector<Mat3> R(n);
  for (std::size_t i = 0; i < n; ++i) {
    R[i] = attitude[i].toRotationMatrix();
    const Clearance cm = map(load[i], vehicle[i], attitude[i]);
    c.vehicle = std::min(c.vehicle, cm.vehicle);
    c.cable = std::min(c.cable, cm.cable);
    c.load = std::min(c.load, cm.load);
  }
  if (n == 0 || n_obs == 0) return c;
  // Chunks of samples, each with an anchor (the mid-point of the cable at its first sample) and a
  // reach: every body point of every sample of the chunk lies within `reach` of the anchor. A
  // signed distance is 1-Lipschitz, so sd(anchor) - reach bounds every body's clearance in the
  // chunk from below (the load's radius subtracted too).
  constexpr std::size_t kChunk = 16;
  struct Chunk {
    std::size_t begin, end;
    Vec3 anchor;
    double reach;
  };
  std::vector<Chunk> chunks;
  for (std::size_t b = 0; b < n; b += kChunk) {
    Chunk ch{b, std::min(n, b + kChunk), 0.5 * (load[b] + vehicle[b]), 0.0};
    for (std::size_t i = ch.begin; i < ch.end; ++i)
      ch.reach = std::max({ch.reach, (load[i] - ch.anchor).norm(), (vehicle[i] - ch.anchor).norm() + body_reach_});
    chunks.push_back(ch);
  }
  std::vector<double> lb(chunks.size());
  std::vector<std::size_t> order(chunks.size());
  for (std::size_t j = 0; j < n_obs; ++j) {
    const Obstacle& ob = sc_.obstacles[j];
    for (std::size_t k = 0; k < chunks.size(); ++k)
      lb[k] = signed_distance(ob, chunks[k].anchor) - chunks[k].reach - sc_.load.radius;
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return lb[a] < lb[b]; });
    double* w = &worst[3 * j];
    for (std::size_t k : order) {
      // The chunk cannot lower any of the three minima: neither can any later one (sorted).
      if (lb[k] >= std::max({w[0], w[1], w[2]})) break;
      for (std::size_t i = chunks[k].begin; i < chunks[k].end; ++i) {
        // Per sample: the load's exact value, then the others only where they can still drop.
        const double s_mid = signed_distance(ob, 0.5 * (load[i] + vehicle[i]));
        const double reach_i = std::max(0.5 * (vehicle[i] - load[i]).norm() + body_reach_, 0.0);
        if (s_mid - reach_i - sc_.load.radius >= std::max({w[0], w[1], w[2]})) continue;
        double d[3];
        one(ob, load[i], vehicle[i], R[i], d);
        for (int b = 0; b < 3; ++b) w[b] = std::min(w[b], d[b]);
      }
    }
    c.vehicle = std::min(c.vehicle, w[0]);
    c.cable = std::min(c.cable, w[1]);
    c.load = std::min(c.load, w[2]);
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
