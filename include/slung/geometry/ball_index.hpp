#pragma once
// Balls of different radii with a spatial index (one k-d tree per class of radii, doubling): which
// balls come within d of a point. The scenes' obstacles by their bounding balls (ClearanceChecker).
#include <memory>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"
#include "slung/map/point_map.hpp"

namespace slung::geometry {

class BallIndex {
 public:
  BallIndex(const std::vector<Vec3>& centres, const std::vector<double>& radii);
  ~BallIndex();
  /// Appends (once each: `mark` is per ball, set to 1 when appended) the index of every ball
  /// whose surface comes within d of p.
  void within(const Vec3& p, double d, std::vector<int>& out, std::vector<char>& mark) const;

 private:
  struct Class {
    double radius = 0.0;
    std::vector<int> ids;
    std::vector<double> radii;
    std::unique_ptr<map::PointMap> index;
  };
  std::vector<Class> classes_;
  mutable std::vector<std::size_t> buf_;
};

/// A ball around obstacle `ob` (ellipsoid: its largest semi-axis; box: its half diagonal;
/// cylinder: cut to [z_lo, z_hi] first, as the parts outside do not matter to the caller).
void bounding_ball(const Obstacle& ob, double z_lo, double z_hi, Vec3& centre, double& radius);

}  // namespace slung::geometry
