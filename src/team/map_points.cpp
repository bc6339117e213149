// The team planner's map hooks (docs/maps.md): the occupancy grid straight from the map's points,
// the map's points as the safe flight sectors' obstacle points, and the candidate checks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_set>

#include "slung/core/deadline.hpp"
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

}  // namespace slung::team
