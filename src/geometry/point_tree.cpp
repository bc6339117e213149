#include "slung/geometry/point_tree.hpp"

#include <algorithm>
#include <numeric>

namespace slung::geometry {

PointTree::PointTree(std::vector<Vec3> points) : pts_(std::move(points)), ids_(pts_.size()), dim_(pts_.size(), 0) {
  std::iota(ids_.begin(), ids_.end(), 0);
  build(0, pts_.size());
}

void PointTree::build(std::size_t lo, std::size_t hi) {
  if (hi - lo <= kLeaf) return;
  // Split at the median of the widest extent.
  Vec3 a = pts_[lo], b = pts_[lo];
  for (std::size_t i = lo; i < hi; ++i) {
    a = a.cwiseMin(pts_[i]);
    b = b.cwiseMax(pts_[i]);
  }
  int d = 0;
  (b - a).maxCoeff(&d);
  const std::size_t mid = lo + (hi - lo) / 2;
  // Sort a permutation of [lo, hi) and apply it to points and ids together.
  std::vector<std::size_t> order(hi - lo);
  std::iota(order.begin(), order.end(), lo);
  std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(mid - lo), order.end(),
                   [&](std::size_t i, std::size_t j) { return pts_[i](d) < pts_[j](d); });
  std::vector<Vec3> p(hi - lo);
  std::vector<int> id(hi - lo);
  for (std::size_t k = 0; k < order.size(); ++k) {
    p[k] = pts_[order[k]];
    id[k] = ids_[order[k]];
  }
  std::copy(p.begin(), p.end(), pts_.begin() + static_cast<std::ptrdiff_t>(lo));
  std::copy(id.begin(), id.end(), ids_.begin() + static_cast<std::ptrdiff_t>(lo));
  dim_[mid] = d;
  build(lo, mid);
  build(mid + 1, hi);
}

}  // namespace slung::geometry
