// Occupied points with a k-d tree; see include/slung/map/point_map.hpp.
#include "slung/map/point_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nanoflann.hpp>

namespace slung::map {
namespace {

struct Cloud {
  const std::vector<Vec3>* pts = nullptr;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i](static_cast<Eigen::Index>(d)); }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3, std::size_t>;

/// A nanoflann result set that hands every point within the radius to a callback (no vector of
/// pairs, no sorting); the callback returns false to stop the search.
template <class F>
struct VisitSet {
  double radius;  // squared [m^2]
  F f;
  bool stopped = false;
  std::size_t n = 0;
  std::size_t size() const { return n; }
  bool full() const { return true; }
  double worstDist() const { return radius; }
  bool addPoint(double /*d2*/, std::size_t i) {
    ++n;
    if (!f(i)) {
      stopped = true;
      return false;
    }
    return true;
  }
};

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& ab, double len2) {
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

struct PointMap::Index {
  Cloud cloud;
  Tree tree;
  explicit Index(const std::vector<Vec3>& pts)
      : cloud{&pts}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
  template <class F>
  void visit(const Vec3& p, double r, F f) const {
    VisitSet<F> set{r * r, f};
    tree.findNeighbors(set, p.data(), nanoflann::SearchParams(32, 0.0f, false));
  }
};

PointMap::PointMap(std::vector<Vec3> points, double radius, std::string source, std::string kind)
    : points_(std::move(points)), radius_(radius), source_(std::move(source)), kind_(std::move(kind)) {
  if (!points_.empty()) {
    lower_ = upper_ = points_.front();
    for (const Vec3& p : points_) {
      lower_ = lower_.cwiseMin(p);
      upper_ = upper_.cwiseMax(p);
    }
  }
  index_ = std::make_unique<Index>(points_);
}

PointMap::~PointMap() = default;

double PointMap::distance(const Vec3& p, double cap) const {
  if (points_.empty()) return std::max(cap, 1e9);
  std::size_t idx = 0;
  double d2 = 0.0;
  nanoflann::KNNResultSet<double, std::size_t> rs(1);
  rs.init(&idx, &d2);
  index_->tree.findNeighbors(rs, p.data(), nanoflann::SearchParams());
  return std::sqrt(d2) - radius_;
}

double PointMap::segment_distance(const Vec3& a, const Vec3& b, double cap) const {
  if (points_.empty()) return std::max(cap, 1e9);
  const Vec3 ab = b - a;
  const double len = ab.norm(), len2 = len * len;
  // An upper bound from the nearest points of a few samples, then every point that can beat it.
  double best = std::numeric_limits<double>::infinity();
  for (double t : {0.0, 0.5, 1.0}) best = std::min(best, distance(a + t * ab, cap) + radius_);
  const Vec3 mid = a + 0.5 * ab;
  index_->visit(mid, 0.5 * len + best, [&](std::size_t i) {
    best = std::min(best, point_segment_distance(points_[i], a, ab, len2));
    return true;
  });
  return best - radius_;
}

void PointMap::points_within(const Vec3& p, double r, std::vector<std::size_t>& out) const {
  if (points_.empty() || !(r >= 0.0)) return;
  index_->visit(p, r, [&](std::size_t i) {
    out.push_back(i);
    return true;
  });
}

bool PointMap::any_within(const Vec3& p, double r) const {
  if (points_.empty() || !(r >= 0.0)) return false;
  bool found = false;
  index_->visit(p, r, [&](std::size_t) {
    found = true;
    return false;
  });
  return found;
}

std::vector<Vec3> PointMap::decimated(std::size_t max_points) const {
  if (max_points == 0) return {};
  const std::size_t stride = (points_.size() + max_points - 1) / max_points;
  std::vector<Vec3> out;
  out.reserve(points_.size() / std::max<std::size_t>(stride, 1) + 1);
  for (std::size_t i = 0; i < points_.size(); i += std::max<std::size_t>(stride, 1)) out.push_back(points_[i]);
  return out;
}

}  // namespace slung::map
