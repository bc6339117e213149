#pragma once
// True geometry of the single-vehicle system for collision checks and metrics (docs/collision.md):
//  - vehicle body: a cylinder of radius (sqrt(3)/2) r_M and half-height h_M/4 about the thrust axis,
//    the largest such cylinder inside the vehicle safety spheroid (r_M, h_M/2);
//  - cable: the segment from the load to the vehicle (a real cable is thin);
//  - load: a sphere of radius r_L.
// Distances are exact Euclidean signed distances of densely sampled body points (vehicle: rings on
// both faces, cable: <= 1 cm spacing); < 0 means penetration.
#include <cstddef>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::geometry {

struct Clearance {
  double vehicle = 1e9, cable = 1e9, load = 1e9;  // [m] minimum over obstacles (and floor if asked)
};

/// Which obstacles a result reports per obstacle (metrics.min_clearance.per_obstacle,
/// docs/formats.md): the named ones, wherever they are, and those that come within kReportRange of
/// the system (ClearanceChecker::trajectory does not evaluate the others: farther than that).
/// Every obstacle would cost a plan of the gap example with 100 small unnamed spheres 5-60 m away
/// 0.56 s instead of 0.02 s (exact body-point distances to each at its closest samples).
inline constexpr double kReportRange = 2.0;  // [m]
/// Whether obstacle j of sc, whose smallest clearance over a trajectory is `clearance`, is reported.
inline bool reported(const Scenario& sc, std::size_t j, double clearance) {
  return !sc.obstacles[j].name.empty() || clearance < kReportRange;
}

class ClearanceChecker {
 public:
  explicit ClearanceChecker(const Scenario& sc);
  /// Minimum clearance of each body to every obstacle; per_obstacle (optional, size 3 * n_obstacles)
  /// receives [vehicle, cable, load] per obstacle.
  Clearance obstacles(const Vec3& load, const Vec3& vehicle, const Quat& attitude,
                      double* per_obstacle = nullptr) const;
  /// The same over a trajectory (n samples): the minimum clearance of each body to every obstacle
  /// and, with a map, to the map; `worst` (size 3 * n_obstacles) receives per obstacle the
  /// minimum over the samples of [vehicle, cable, load] for the obstacles it evaluates: the named
  /// ones and those within kReportRange of the system (1e9 for the others: farther than that).
  /// The minima are exact
  /// (the values obstacles() gives at the samples): the obstacles are found through an index of
  /// their bounding balls, and evaluated in full only at the samples where a 1-Lipschitz lower
  /// bound could beat their current minimum.
  Clearance trajectory(const std::vector<Vec3>& load, const std::vector<Vec3>& vehicle,
                       const std::vector<Quat>& attitude, std::vector<double>& worst) const;
  /// Clearances of each body to the scenario's map alone (1e9 without a map).
  Clearance map(const Vec3& load, const Vec3& vehicle, const Quat& attitude) const;
  /// Height of the lowest point of the system above the floor [m].
  double floor_clearance(const Vec3& load, const Vec3& vehicle, const Quat& attitude) const;
  std::size_t num_obstacles() const { return sc_.obstacles.size(); }

 private:
  const Scenario& sc_;
  std::vector<Vec3> body_points_;  // vehicle body sample points in the body frame
  double body_reach_ = 0.0;        // [m] largest |body point|
  /// Exact clearances of the three bodies to obstacle `ob` at one sample.
  void one(const Obstacle& ob, const Vec3& load, const Vec3& vehicle, const Mat3& R, double out[3]) const;
};

}  // namespace slung::geometry
