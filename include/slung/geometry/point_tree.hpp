#pragma once
// A static k-d tree over points with radius queries that allocate nothing: the indices found are
// written into a caller's buffer (the planner's per-stage candidate lists, plan/safety.hpp).
// Built once (O(n log n)); a query visits the subtrees whose slab reaches the ball.
#include <cstddef>
#include <vector>

#include "slung/core/types.hpp"

namespace slung::geometry {

class PointTree {
 public:
  PointTree() = default;
  explicit PointTree(std::vector<Vec3> points);
  std::size_t size() const { return pts_.size(); }
  /// Calls f(i) for every input index i whose point lies within r of p (|p_i - p| <= r), in no
  /// particular order. No allocation.
  template <class F>
  void within(const Vec3& p, double r, F&& f) const {
    if (!pts_.empty()) visit(0, pts_.size(), p, r, r * r, f);
  }

 private:
  static constexpr std::size_t kLeaf = 8;
  template <class F>
  void visit(std::size_t lo, std::size_t hi, const Vec3& p, double r, double r2, F& f) const {
    while (hi - lo > kLeaf) {
      const std::size_t mid = lo + (hi - lo) / 2;
      const int d = dim_[mid];
      const double delta = p(d) - pts_[mid](d);
      if ((pts_[mid] - p).squaredNorm() <= r2) f(ids_[mid]);
      // The left part has coordinates <= the split's, the right part >=.
      if (delta <= r) visit(lo, mid, p, r, r2, f);
      if (delta >= -r) {
        lo = mid + 1;
        continue;
      }
      return;
    }
    for (std::size_t i = lo; i < hi; ++i)
      if ((pts_[i] - p).squaredNorm() <= r2) f(ids_[i]);
  }
  void build(std::size_t lo, std::size_t hi);
  std::vector<Vec3> pts_;   // in tree order
  std::vector<int> ids_;    // input index of each
  std::vector<int> dim_;    // split dimension at each median position
};

}  // namespace slung::geometry
