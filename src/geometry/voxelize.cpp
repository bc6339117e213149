// A scenario's obstacles as occupied voxels; see include/slung/geometry/voxelize.hpp.
#include "slung/geometry/voxelize.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "slung/geometry/ball_index.hpp"
#include "slung/geometry/shapes.hpp"

namespace slung::geometry {

std::vector<Vec3> occupied_voxels(const Scenario& sc, double h) {
  const double z_lo = sc.world.floor_z(), z_hi = sc.world.has_bounds ? sc.world.upper.z() : z_lo + 10.0;
  std::set<std::tuple<long, long, long>> cells;
  for (const Obstacle& ob : sc.obstacles) {
    Vec3 c;
    double r = 0.0;
    bounding_ball(ob, z_lo, z_hi, c, r);
    Vec3 lo = c - Vec3::Constant(r + h), hi = c + Vec3::Constant(r + h);
    if (ob.shape == Obstacle::Shape::Box) {  // tighter than its ball
      lo = ob.min - Vec3::Constant(h);
      hi = ob.max + Vec3::Constant(h);
    }
    lo.z() = std::max(lo.z(), z_lo);
    hi.z() = std::min(hi.z(), z_hi);
    if (sc.world.has_bounds) {
      lo = lo.cwiseMax(sc.world.lower);
      hi = hi.cwiseMin(sc.world.upper);
    }
    const auto i0 = static_cast<long>(std::floor(lo.x() / h)), i1 = static_cast<long>(std::ceil(hi.x() / h));
    const auto j0 = static_cast<long>(std::floor(lo.y() / h)), j1 = static_cast<long>(std::ceil(hi.y() / h));
    const auto k0 = static_cast<long>(std::floor(lo.z() / h)), k1 = static_cast<long>(std::ceil(hi.z() / h));
    for (long k = k0; k < k1; ++k)
      for (long j = j0; j < j1; ++j)
        for (long i = i0; i < i1; ++i) {
          const Vec3 p((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
          if (signed_distance(ob, p) <= 0.5 * h) cells.emplace(i, j, k);
        }
  }
  std::vector<Vec3> out;
  out.reserve(cells.size());
  for (const auto& [i, j, k] : cells) out.emplace_back((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
  return out;
}

}  // namespace slung::geometry
