// The map as obstacles the single planner can use; see include/slung/map/point_map.hpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "slung/map/point_map.hpp"

namespace slung::map {

std::vector<Obstacle> map_obstacles(const PointMap& m, double block) {
  if (m.size() == 0) return {};
  // Occupied blocks: key -> the indices of their points.
  const Vec3 origin = m.lower();
  auto cell = [&](const Vec3& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor((p.x() - origin.x()) / block)),
                           static_cast<int>(std::floor((p.y() - origin.y()) / block)),
                           static_cast<int>(std::floor((p.z() - origin.z()) / block)));
  };
  auto pack = [](const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x()) << 42) ^ (static_cast<std::int64_t>(c.y() & 0x1fffff) << 21) ^
           static_cast<std::int64_t>(c.z() & 0x1fffff);
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> blocks;
  std::unordered_map<std::int64_t, Eigen::Vector3i> where;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const Eigen::Vector3i c = cell(m.points()[i]);
    const std::int64_t k = pack(c);
    auto& v = blocks[k];
    if (v.empty()) where.emplace(k, c);
    v.push_back(static_cast<std::uint32_t>(i));
  }
  const double r = std::max(m.radius(), 1e-3);  // an obstacle must have extent
  std::vector<Obstacle> out;
  // Connected components of the occupied blocks (26-neighbourhood).
  std::unordered_map<std::int64_t, int> comp;
  std::vector<std::int64_t> stack, members;
  std::vector<std::pair<int, std::int64_t>> order;
  for (const auto& [k, c] : where) order.emplace_back(0, k);
  std::sort(order.begin(), order.end());  // a fixed order (the hash map's is not)
  for (const auto& [unused, k0] : order) {
    if (comp.count(k0)) continue;
    members.clear();
    stack.assign(1, k0);
    comp[k0] = 1;
    while (!stack.empty()) {
      const std::int64_t k = stack.back();
      stack.pop_back();
      members.push_back(k);
      const Eigen::Vector3i c = where.at(k);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::int64_t kn = pack(c + Eigen::Vector3i(dx, dy, dz));
            if (!blocks.count(kn) || comp.count(kn)) continue;
            comp[kn] = 1;
            stack.push_back(kn);
          }
    }
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::int64_t k : members)
      for (std::uint32_t i : blocks.at(k)) {
        lo = lo.cwiseMin(m.points()[i]);
        hi = hi.cwiseMax(m.points()[i]);
      }
    if ((hi - lo).head<2>().maxCoeff() <= kCompactWidth) {
      // Narrow in plan (a trunk, a post): one vertical cylinder around its points' balls.
      Obstacle ob;
      ob.shape = Obstacle::Shape::Cylinder;
      ob.name = "map";
      ob.center = Vec3(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), 0.0);
      double rad = 0.0;
      for (std::int64_t k : members)
        for (std::uint32_t i : blocks.at(k)) rad = std::max(rad, (m.points()[i] - ob.center).head<2>().norm());
      ob.radius = rad + r;
      ob.z_min = lo.z() - r;
      ob.z_max = hi.z() + r;
      out.push_back(ob);
      continue;
    }
    // Otherwise (walls, shelves): per column of blocks, runs of consecutive blocks, each the
    // bounding box of its points' balls.
    std::sort(members.begin(), members.end(), [&](std::int64_t u, std::int64_t v) {
      const auto& a = where.at(u);
      const auto& b = where.at(v);
      return std::make_tuple(a.x(), a.y(), a.z()) < std::make_tuple(b.x(), b.y(), b.z());
    });
    for (std::size_t i = 0; i < members.size();) {
      const Eigen::Vector3i c0 = where.at(members[i]);
      Vec3 blo = Vec3::Constant(1e300), bhi = Vec3::Constant(-1e300);
      std::size_t j = i;
      int z = c0.z();
      for (; j < members.size(); ++j) {
        const Eigen::Vector3i cj = where.at(members[j]);
        if (cj.x() != c0.x() || cj.y() != c0.y() || cj.z() != z) break;
        for (std::uint32_t p : blocks.at(members[j])) {
          blo = blo.cwiseMin(m.points()[p]);
          bhi = bhi.cwiseMax(m.points()[p]);
        }
        ++z;
      }
      Obstacle ob;
      ob.shape = Obstacle::Shape::Box;
      ob.name = "map";
      ob.min = blo - Vec3::Constant(r);
      ob.max = bhi + Vec3::Constant(r);
      out.push_back(ob);
      i = j;
    }
  }
  return out;
}

const std::vector<Obstacle>& PointMap::obstacles(double block) const {
  const std::lock_guard<std::mutex> lock(obstacles_mutex_);
  if (!(obstacles_block_ == block)) {
    obstacles_ = map_obstacles(*this, block);
    obstacles_block_ = block;
  }
  return obstacles_;
}

}  // namespace slung::map
