#pragma once
// A map of the world as occupied points (docs/maps.md): the union of balls of radius `radius`
// around `points`, with a k-d tree (nanoflann) for nearest-point and radius queries.
//  - point clouds (PLY, PCD): the file's points, radius = map.resolution / 2 (a surface sampled
//    every `resolution` lies within half of it of its nearest sample);
//  - OctoMap: the centres of the occupied voxels at the tree's finest resolution h, radius
//    h sqrt(3) / 2 (the ball that encloses the voxel).
// Distances to the map are exact for that union of balls: |p - nearest point| - radius.
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::map {

class PointMap {
 public:
  /// Builds the index (O(n log n)). `source` names the file in messages. radius >= 0.
  PointMap(std::vector<Vec3> points, double radius, std::string source, std::string kind);
  ~PointMap();
  PointMap(const PointMap&) = delete;
  PointMap& operator=(const PointMap&) = delete;

  std::size_t size() const { return points_.size(); }
  const std::vector<Vec3>& points() const { return points_; }
  double radius() const { return radius_; }            // [m] each point is a ball of this radius
  const std::string& source() const { return source_; }  // the file it was read from
  const std::string& kind() const { return kind_; }      // "point_cloud" or "octomap"
  const Vec3& lower() const { return lower_; }           // bounding box of the points [m]
  const Vec3& upper() const { return upper_; }

  /// Signed distance [m] from p to the occupied set (< 0 inside a ball). When no point lies
  /// within `cap` + radius of p, returns a value >= cap (cap bounds the search, not the answer's
  /// accuracy below it).
  double distance(const Vec3& p, double cap = 1e9) const;
  /// Signed distance of the segment [a, b] to the occupied set, exact (point-segment distances of
  /// the points near the segment); >= cap when nothing is within cap.
  double segment_distance(const Vec3& a, const Vec3& b, double cap = 1e9) const;
  /// Indices of the points whose centre lies within r of p (unsorted), appended to `out`.
  void points_within(const Vec3& p, double r, std::vector<std::size_t>& out) const;
  /// True when some point's centre lies within r of p.
  bool any_within(const Vec3& p, double r) const;
  /// At most `max_points` points spread over the map (every k-th point of a spatially sorted
  /// copy), for the viewer.
  std::vector<Vec3> decimated(std::size_t max_points) const;
  /// map_obstacles(*this, block), computed on the first call for that block size (the reader
  /// asks for it, so that it is part of indexing) and kept.
  const std::vector<Obstacle>& obstacles(double block) const;

 private:
  struct Index;
  std::vector<Vec3> points_;
  double radius_ = 0.0;
  std::string source_, kind_;
  Vec3 lower_ = Vec3::Zero(), upper_ = Vec3::Zero();
  std::unique_ptr<Index> index_;
  mutable std::mutex obstacles_mutex_;
  mutable double obstacles_block_ = -1.0;
  mutable std::vector<Obstacle> obstacles_;
};

/// The map's occupied space as obstacles the planner encloses by ellipsoids: the points are binned
/// into blocks of `block` (cubes), and each connected set of occupied blocks (26-neighbourhood)
/// becomes, when it is at most kCompactWidth wide in plan (a trunk, a post), one vertical cylinder
/// around its points' balls, else one box per run of consecutive occupied blocks of each column
/// (the bounding box of its points' balls: a wall is a row of columns, a shelf above a gap stays
/// apart from what is below). Every point's ball lies inside one of them. O(points).
inline constexpr double kCompactWidth = 1.0;  // [m]
std::vector<Obstacle> map_obstacles(const PointMap& m, double block);


}  // namespace slung::map
