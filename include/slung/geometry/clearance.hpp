#pragma once
// True geometry of the single-vehicle system for collision checks and metrics (docs/collision.md):
//  - vehicle body: a cylinder of radius (sqrt(3)/2) r_M and half-height h_M/4 about the thrust axis,
//    the largest such cylinder inside the vehicle safety spheroid (r_M, h_M/2);
//  - cable: the segment from the load to the vehicle (a real cable is thin);
//  - load: a sphere of radius r_L.
// Distances are exact Euclidean signed distances of densely sampled body points (vehicle: rings on
// both faces, cable: <= 1 cm spacing); < 0 means penetration.
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::geometry {

struct Clearance {
  double vehicle = 1e9, cable = 1e9, load = 1e9;  // [m] minimum over obstacles (and floor if asked)
};

class ClearanceChecker {
 public:
  explicit ClearanceChecker(const Scenario& sc);
  /// Minimum clearance of each body to every obstacle; per_obstacle (optional, size 3 * n_obstacles)
  /// receives [vehicle, cable, load] per obstacle.
  Clearance obstacles(const Vec3& load, const Vec3& vehicle, const Quat& attitude,
                      double* per_obstacle = nullptr) const;
  /// Height of the lowest point of the system above the floor [m].
  double floor_clearance(const Vec3& load, const Vec3& vehicle, const Quat& attitude) const;
  std::size_t num_obstacles() const { return sc_.obstacles.size(); }

 private:
  const Scenario& sc_;
  std::vector<Vec3> body_points_;  // vehicle body sample points in the body frame
};

}  // namespace slung::geometry
