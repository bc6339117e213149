#pragma once
#include <string>
// 3D occupancy grid of the scenario obstacles for the team planner (seed Algorithm 4's "O"),
// with an exact Euclidean distance transform (Felzenszwalb & Huttenlocher 2012, separable).
//
// Cell (i, j, k) covers [lower + (i,j,k) h, lower + (i+1,j+1,k+1) h], h = resolution; its
// centre is lower + (i+1/2, j+1/2, k+1/2) h. A cell is marked occupied when the obstacle's
// signed distance at the centre is <= inflation + h sqrt(3)/2, so every point of a FREE cell is
// at least `inflation` away from every obstacle (signed distance is 1-Lipschitz). The floor
// (world.lower.z) is an obstacle too. Everything outside the grid counts as occupied.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"
#include "slung/map/point_map.hpp"

namespace slung::team {

using Index3 = Eigen::Vector3i;

struct MapSettings {
  double resolution = 0.1;          // [m] h (TeamPlannerSettings::grid_resolution)
  double inflation = 0.05;          // [m] clearance every free point keeps from obstacles/floor
  double column_height = 0.0;       // [m] a cell is also blocked when anything within this height
                                    // ABOVE it is blocked (room for the vehicles over the load)
  double padding = 1.5;             // [m] extent beyond start/goal/obstacles when the world has
                                    // no bounds (world.has_bounds == false)
  double ceiling_padding = 2.0;     // [m] height above max(start, goal) z for unbounded worlds
  bool floor_is_obstacle = true;
};

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  /// Empty (all free) grid covering [lower, upper] (rounded up to whole cells).
  /// `bounds_keys`: the scenario keys the bounds came from, for error messages.
  OccupancyGrid(const Vec3& lower, const Vec3& upper, double resolution, const std::string& bounds_keys = "world.bounds");
  /// Grid of the scenario's obstacles inside world.bounds (or a box around start, goal and the
  /// obstacles when unbounded). Throws InvalidInput for a non-positive resolution or a grid of
  /// more than 64 M cells.
  static OccupancyGrid from_scenario(const Scenario& scenario, const MapSettings& settings);

  int nx() const { return dims_.x(); }
  int ny() const { return dims_.y(); }
  int nz() const { return dims_.z(); }
  const Index3& dims() const { return dims_; }
  std::size_t size() const { return occ_.size(); }
  double resolution() const { return h_; }
  const Vec3& lower() const { return lower_; }
  Vec3 upper() const { return lower_ + dims_.cast<double>() * h_; }
  double inflation() const { return inflation_; }

  bool in_bounds(const Index3& c) const {
    return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < dims_.x() && c.y() < dims_.y() && c.z() < dims_.z();
  }
  std::size_t linear(const Index3& c) const {
    return (static_cast<std::size_t>(c.z()) * dims_.y() + c.y()) * dims_.x() + c.x();
  }
  Index3 unlinear(std::size_t idx) const;
  /// Cell containing p (may be out of bounds).
  Index3 cell_of(const Vec3& p) const;
  Vec3 center_of(const Index3& c) const { return lower_ + (c.cast<double>() + Vec3::Constant(0.5)) * h_; }
  Vec3 cell_min(const Index3& c) const { return lower_ + c.cast<double>() * h_; }
  Vec3 cell_max(const Index3& c) const { return lower_ + (c.cast<double>() + Vec3::Ones()) * h_; }

  bool occupied(const Index3& c) const { return !in_bounds(c) || occ_[linear(c)] != 0; }
  bool occupied_linear(std::size_t idx) const { return occ_[idx] != 0; }  // idx < size()
  bool occupied(const Vec3& p) const { return occupied(cell_of(p)); }
  bool free(const Vec3& p) const { return !occupied(p); }
  void set_occupied(const Index3& c, bool value = true);
  std::size_t count_occupied() const;
  const std::vector<std::uint8_t>& data() const { return occ_; }

  /// Marks every cell within `radius` (cell-centre distance) of an occupied cell as occupied.
  void inflate(double radius);
  /// Marks every cell within horizontal distance `radius` (cell centres, same layer) of an
  /// occupied cell as occupied; with border_occupied the grid's sides count as occupied too.
  /// Clears the distance field and the integral.
  void inflate_horizontally(double radius, bool border_occupied, int threads = 0);
  /// The transform inflate_horizontally thresholds: per cell, the squared horizontal distance
  /// (in cells^2, same layer) to the nearest occupied cell centre, so that several radii can be
  /// applied from one transform (the team's room levels).
  std::vector<float> horizontal_sq_distance(bool border_occupied, int threads = 0) const;
  /// inflate_horizontally with a transform of this grid from horizontal_sq_distance.
  void inflate_horizontally(const std::vector<float>& horizontal_sq, double radius);
  /// Blocks every cell that has an occupied cell within `height` above it in its column.
  void extrude_down(double height);

  /// Exact Euclidean distance transform: distance [m] from each cell centre to the nearest
  /// occupied cell centre (0 in occupied cells, capped at 1e9 without obstacles).
  void compute_distance_field(int threads = 0);  // threads: 0 = hardware concurrency (same result)
  bool has_distance_field() const { return !dist_.empty(); }
  /// Distance [m] from the cell of p to the nearest occupied cell (0 outside the grid);
  /// requires compute_distance_field().
  double distance(const Vec3& p) const;
  double distance(const Index3& c) const;

  /// 3D summed-area table of the occupancy: makes box_free() O(1). Invalidated by edits.
  void compute_integral();
  bool has_integral() const { return !integral_.empty(); }
  /// True when every cell of the index box [lo, hi] (inclusive) is free (false if any part
  /// lies outside the grid; true for an empty box lo > hi).
  bool box_free(const Index3& lo, const Index3& hi) const;

 private:
  Vec3 lower_ = Vec3::Zero();
  Index3 dims_ = Index3::Zero();
  double h_ = 0.1;
  double inflation_ = 0.0;
  std::vector<std::uint8_t> occ_;
  std::vector<float> dist_;         // [m]
  std::vector<std::int32_t> integral_;  // (nx+1)(ny+1)(nz+1) prefix sums of occ_
};

/// Marks every cell whose centre lies within `thr` of the map's occupied set (a point's ball),
/// one pass over the map's points inside the grid (src/team/map_points.cpp).
void mark_map_points(OccupancyGrid& g, const map::PointMap& m, double thr);

/// sc.obstacles when there are at most kNearPathFrom of them or none comes within `reach` of a
/// point of `path`; else (in `storage`) those whose bounding balls do, in their order, found
/// through an index (src/team/map_points.cpp): the team's stages and checks on large scenes.
inline constexpr std::size_t kNearPathFrom = 256;
const std::vector<Obstacle>& obstacles_near_path(const Scenario& sc, const std::vector<Vec3>& path, double reach,
                                                 std::vector<Obstacle>& storage);

/// One-dimensional squared EDT of Felzenszwalb & Huttenlocher (exposed for tests):
/// out[q] = min_p (q - p)^2 + f[p], f = 0 at sites and a large value elsewhere.
void distance_transform_1d(const float* f, int n, float* out, int* v, float* z);

}  // namespace slung::team
