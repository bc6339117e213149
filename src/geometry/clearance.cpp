#include "slung/geometry/clearance.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "slung/geometry/ball_index.hpp"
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
  for (std::size_t i = 0; i < n; ++i) R[i] = attitude[i].toRotationMatrix();
  if (sc_.point_map && n > 0) {
    // The map's minima, exact, with map()'s values where they can be the minimum: a distance is
    // 1-Lipschitz, so the vehicle's points lie no closer than its centre's distance less its reach,
    // and every point of the cable lies within 1/8 of its length of one of its five quarter points.
    // The samples are visited by increasing bound, up to the first that cannot lower the minimum.
    const map::PointMap& m = *sc_.point_map;
    std::vector<double> bv(n), bc(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 d = vehicle[i] - load[i];
      const double dl = m.distance(load[i]), dv = m.distance(vehicle[i]);
      c.load = std::min(c.load, dl - sc_.load.radius);
      bv[i] = dv - body_reach_;
      bc[i] = std::min({dl, dv, m.distance(load[i] + 0.25 * d), m.distance(load[i] + 0.5 * d),
                        m.distance(load[i] + 0.75 * d)}) - 0.125 * d.norm();
    }
    std::vector<std::size_t> order(n);
    auto by = [&](const std::vector<double>& bound) {
      for (std::size_t i = 0; i < n; ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) { return bound[u] < bound[v]; });
    };
    by(bv);
    for (std::size_t i : order) {
      if (!(bv[i] < c.vehicle)) break;
      for (const Vec3& p : body_points_) c.vehicle = std::min(c.vehicle, m.distance(vehicle[i] + R[i] * p));
    }
    by(bc);
    for (std::size_t i : order) {
      if (!(bc[i] < c.cable)) break;
      c.cable = std::min(c.cable, m.segment_distance(load[i], vehicle[i]));
    }
  }
  if (n == 0 || n_obs == 0) return c;
  // Chunks of samples; per chunk and body an anchor (the body's centre at the chunk's first
  // sample: vehicle, cable mid-point, load) and a reach: every point of that body at every sample
  // of the chunk lies within `reach` of the anchor. A signed distance is 1-Lipschitz, so
  // sd(anchor) - reach bounds the body's clearance over the chunk from below; per sample the same
  // with the sample's own centre. A body is evaluated in full only where its bound is below its
  // minimum so far.
  constexpr std::size_t kChunk = 16;
  struct Chunk {
    std::size_t begin, end;
    Vec3 anchor[3];
    double reach[3];
  };
  const double rL = sc_.load.radius;
  std::vector<Chunk> chunks;
  for (std::size_t b = 0; b < n; b += kChunk) {
    Chunk ch{b, std::min(n, b + kChunk), {vehicle[b], 0.5 * (load[b] + vehicle[b]), load[b]}, {0.0, 0.0, 0.0}};
    for (std::size_t i = ch.begin; i < ch.end; ++i) {
      ch.reach[0] = std::max(ch.reach[0], (vehicle[i] - ch.anchor[0]).norm() + body_reach_);
      ch.reach[1] = std::max({ch.reach[1], (load[i] - ch.anchor[1]).norm(), (vehicle[i] - ch.anchor[1]).norm()});
      ch.reach[2] = std::max(ch.reach[2], (load[i] - ch.anchor[2]).norm() + rL);
    }
    chunks.push_back(ch);
  }
  // Which obstacles are evaluated exactly (reported per obstacle, reported()): the named ones and
  // those that come within kReportRange of some body at some sample, found through an index of
  // their bounding balls, queried at each chunk's cable anchor; the rest only when none comes
  // that close, so that the minima stay exact.
  std::vector<int> cand;
  {
    double z_lo = 1e300, z_hi = -1e300, reach_max = 0.0;
    for (const Chunk& ch : chunks) reach_max = std::max(reach_max, ch.reach[1] + body_reach_ + rL);
    for (std::size_t i = 0; i < n; ++i) {
      z_lo = std::min({z_lo, load[i].z(), vehicle[i].z()});
      z_hi = std::max({z_hi, load[i].z(), vehicle[i].z()});
    }
    z_lo -= kReportRange + reach_max;
    z_hi += kReportRange + reach_max;
    std::vector<Vec3> centres(n_obs);
    std::vector<double> radii(n_obs);
    for (std::size_t j = 0; j < n_obs; ++j) bounding_ball(sc_.obstacles[j], z_lo, z_hi, centres[j], radii[j]);
    std::vector<char> mark(n_obs, 0);
    const BallIndex index(centres, radii);
    for (const Chunk& ch : chunks) index.within(ch.anchor[1], ch.reach[1] + body_reach_ + rL + kReportRange, cand, mark);
    for (std::size_t j = 0; j < n_obs; ++j)  // and the named ones wherever they are
      if (!sc_.obstacles[j].name.empty() && !mark[j]) cand.push_back(static_cast<int>(j)), mark[j] = 1;
    std::sort(cand.begin(), cand.end());
  }
  std::vector<std::array<double, 3>> lb(chunks.size());
  std::vector<std::size_t> order(chunks.size());
  std::vector<char> done(n_obs, 0);
  for (std::size_t jj = 0; jj < n_obs; ++jj) {
    std::size_t j = 0;
    if (jj < cand.size()) {
      j = static_cast<std::size_t>(cand[jj]);
    } else {
      // Past the candidates: the rest only when nothing came within kReportRange.
      if (std::min({c.vehicle, c.cable, c.load}) < kReportRange) break;
      while (j < n_obs && done[j]) ++j;
      if (j == n_obs) break;
    }
    done[j] = 1;
    const Obstacle& ob = sc_.obstacles[j];
    double* w = &worst[3 * j];
    for (std::size_t k = 0; k < chunks.size(); ++k)
      for (int b = 0; b < 3; ++b) lb[k][b] = signed_distance(ob, chunks[k].anchor[b]) - chunks[k].reach[b];
    // Nearest chunks first, so that the minima drop early and the others are skipped.
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) {
      return std::min({lb[u][0], lb[u][1], lb[u][2]}) < std::min({lb[v][0], lb[v][1], lb[v][2]});
    });
    for (std::size_t k : order) {
        if (lb[k][0] >= w[0] && lb[k][1] >= w[1] && lb[k][2] >= w[2]) continue;
        for (std::size_t i = chunks[k].begin; i < chunks[k].end; ++i) {
          if (lb[k][0] < w[0]) {
            const Vec3& v = vehicle[i];
            if (signed_distance(ob, v) - body_reach_ < w[0])
              for (const Vec3& p : body_points_) w[0] = std::min(w[0], signed_distance(ob, v + R[i] * p));
          }
          if (lb[k][1] < w[1]) {
            // The cable in 8 pieces: sd(piece centre) - half its length bounds the piece.
            const Vec3 d = (vehicle[i] - load[i]) / 8.0;
            const double half = 0.5 * d.norm();
            double lo = 1e300;
            for (int q = 0; q < 8 && lo >= w[1]; ++q) lo = std::min(lo, signed_distance(ob, load[i] + (q + 0.5) * d) - half);
            if (lo < w[1]) w[1] = std::min(w[1], segment_signed_distance(ob, load[i], vehicle[i], 0.01));
          }
          if (lb[k][2] < w[2]) w[2] = std::min(w[2], signed_distance(ob, load[i]) - rL);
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
