// The team planner's map hooks (docs/maps.md): the occupancy grid straight from the map's points,
// the map's points as the safe flight sectors' obstacle points, and the candidate checks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "slung/core/deadline.hpp"
#include "slung/geometry/ball_index.hpp"
#include "slung/team/map.hpp"
#include "slung/team/tension.hpp"

namespace slung::team {

void mark_map_points(OccupancyGrid& g, const map::PointMap& m, double thr) {
  // A cell is blocked when its centre is within thr of a ball: centre distance <= thr + radius.
  const double r = thr + m.radius(), r2 = r * r, h = g.resolution();
  const Vec3 lo = g.lower() - Vec3::Constant(r), hi = g.upper() + Vec3::Constant(r);
  std::size_t n = 0;
  for (const Vec3& p : m.points()) {
    if ((++n & 0xffff) == 0) throw_if_deadline_passed("map");
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
    Index3 c0, c1;
    for (int a = 0; a < 3; ++a) {
      c0(a) = std::max(0, static_cast<int>(std::floor((p(a) - r - g.lower()(a)) / h - 0.5)));
      c1(a) = std::min(g.dims()(a) - 1, static_cast<int>(std::ceil((p(a) + r - g.lower()(a)) / h - 0.5)));
    }
    for (int k = c0.z(); k <= c1.z(); ++k)
      for (int j = c0.y(); j <= c1.y(); ++j)
        for (int i = c0.x(); i <= c1.x(); ++i) {
          const Index3 c(i, j, k);
          if ((g.center_of(c) - p).squaredNorm() <= r2 && !g.occupied(c)) g.set_occupied(c);
        }
  }
}

bool map_clear(const map::PointMap& m, const Vec3& xL, const Vec3& x, double vehicle_radius, double cable_radius) {
  return m.distance(x) >= vehicle_radius && m.segment_distance(xL, x) >= cable_radius;
}

void append_map_points(const map::PointMap& m, double spacing, const Vec3& lo, const Vec3& hi, std::vector<Vec3>& out) {
  // Through the index: the points within the region's circumscribed ball, then the box test, one
  // point kept per cube of `spacing` (the sectors' own obstacle points are that far apart).
  const Vec3 c = 0.5 * (lo + hi);
  std::vector<std::size_t> idx;
  m.points_within(c, 0.5 * (hi - lo).norm(), idx);
  std::unordered_set<std::int64_t> taken;
  const double s = std::max(spacing, 1e-3);
  for (std::size_t i : idx) {
    const Vec3& p = m.points()[i];
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
    const Vec3 f = ((p - lo) / s).array().floor();
    const std::int64_t key = (static_cast<std::int64_t>(f.x()) << 42) ^ (static_cast<std::int64_t>(f.y()) << 21) ^
                             static_cast<std::int64_t>(f.z());
    if (taken.insert(key).second) out.push_back(p);
  }
}

const std::vector<Obstacle>& obstacles_near_path(const Scenario& sc, const std::vector<Vec3>& path, double reach,
                                                 std::vector<Obstacle>& storage) {
  if (sc.obstacles.size() <= kNearPathFrom || path.empty()) return sc.obstacles;
  double z_lo = 1e300, z_hi = -1e300;
  for (const Vec3& p : path) {
    z_lo = std::min(z_lo, p.z());
    z_hi = std::max(z_hi, p.z());
  }
  std::vector<Vec3> centres(sc.obstacles.size());
  std::vector<double> radii(sc.obstacles.size());
  for (std::size_t j = 0; j < sc.obstacles.size(); ++j)
    geometry::bounding_ball(sc.obstacles[j], z_lo - reach, z_hi + reach, centres[j], radii[j]);
  const geometry::BallIndex index(centres, radii);
  std::vector<int> hit;
  std::vector<char> mark(sc.obstacles.size(), 0);
  // Path samples at most half the reach apart (the query radius covers the gaps).
  Vec3 last = path.front();
  index.within(last, reach, hit, mark);
  for (const Vec3& p : path) {
    if ((p - last).norm() < 0.25 * reach && &p != &path.back()) continue;
    index.within(p, reach + (p - last).norm(), hit, mark);
    last = p;
  }
  if (hit.empty()) return sc.obstacles;
  std::sort(hit.begin(), hit.end());
  storage.clear();
  for (int j : hit) storage.push_back(sc.obstacles[j]);
  return storage;
}

std::vector<Obstacle> near_load_path_obstacles(const Scenario& sc, const bernstein::PiecewiseBernstein& load) {
  if (sc.obstacles.size() <= kNearPathFrom) return sc.obstacles;
  std::vector<Vec3> path;
  const int n = 400;
  for (int s = 0; s <= n; ++s) path.push_back(load.evaluate3(load.duration() * s / n));
  std::vector<Obstacle> storage;
  const auto& near = obstacles_near_path(sc, path, sc.cable.length + sc.vehicle.radius + 3.0, storage);
  return &near == &storage ? std::move(storage) : near;
}

}  // namespace slung::team
