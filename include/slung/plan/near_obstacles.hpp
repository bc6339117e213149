#pragma once
// The single-vehicle planner on large scenes and maps (docs/maps.md): it plans on the obstacles
// near its path only, found through spatial indexes, and never drops one that a constraint would
// have seen.
//  - A primitive is near when the cable's midpoint comes within its relevance radius: beyond it,
//    the far-field lower bound of every planner constraint of the pair (docs/collision.md) exceeds
//    planner.near_active, whatever the attitude and the cable's direction, so the pair's augmented
//    term and its curvature are exactly zero (relevance_radius()).
//  - A map's occupied space becomes cylinders and boxes (map::map_obstacles), which the planner
//    encloses by ellipsoids like any primitive, and which are near or not like any primitive.
// The set grows lazily: first what is near the straight line from start to goal, then, after each
// solve, what is near the planned trajectory (every constraint substep) and was not in the set,
// until a solve adds nothing: the last plan's constraints are then those of the planner on every
// obstacle and the whole map. The dense check measures the true geometry of all of them.
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/map/point_map.hpp"
#include "slung/plan/planner.hpp"

namespace slung::plan {

/// Radius [m] around the cable's midpoint beyond which every planner constraint (vehicle, cable,
/// load) against an obstacle ellipsoid, whose shape (with the margin) has eigenvalues in
/// [o_min, o_max] and trace in [tr_min, tr_max], is > planner.near_active for any attitude and
/// cable direction (the far-field bound of docs/collision.md with the rho range of the method).
double relevance_radius(const Scenario& sc, double o_min, double o_max, double tr_min, double tr_max);

/// Constraint value up to which an obstacle is gathered at a state (c = p' Q^-1 p - 1 of the
/// planner's pairs, evaluated exactly with the vehicle axis upright): above it, a pair cannot reach
/// planner.near_active between the checked substeps nor at the vehicle's tilt (tested).
inline constexpr double kGatherBelow = 1.5;

class NearObstacles {
 public:
  /// Indexes sc's primitives (their planner ellipsoids' centres, by relevance radius) and its map.
  explicit NearObstacles(const Scenario& sc);
  ~NearObstacles();
  /// Adds every candidate (within its relevance radius of the cable's midpoint) whose planner
  /// constraints at x (tilt set to zero) are <= `below`; returns how many were added.
  int gather(const State& x, double below = kGatherBelow);
  /// sc with the obstacles gathered so far: the primitives in their order, then the map's boxes
  /// (no map: the planner sees boxes, the checks the map).
  Scenario planning_scenario() const;
  std::size_t primitives() const { return taken_prim_; }
  std::size_t blocks() const { return taken_runs_; }
  std::size_t map_boxes() const { return runs_.size(); }

 private:
  struct Class;
  struct Candidate;
  /// The smallest planner constraint of candidate i at x (its one-obstacle SafetyModel, built once).
  double min_constraint(std::size_t i, const State& x);
  const Obstacle& obstacle(std::size_t i) const {
    return i < sc_.obstacles.size() ? sc_.obstacles[i] : runs_[i - sc_.obstacles.size()];
  }
  const Scenario& sc_;
  Scenario one_;  // sc without obstacles or map: the one-obstacle models' scenario
  std::vector<Obstacle> runs_;  // the map as obstacles (map_obstacles)
  std::vector<Class> classes_;
  std::vector<Candidate> cand_;  // the primitives, then the map's boxes
  std::size_t taken_prim_ = 0, taken_runs_ = 0;
  std::vector<std::size_t> buf_;
  std::vector<double> c_;
};

/// A complete plan (plan_to_goal<M>) on the obstacles near the path (above; at most `max_rounds`
/// solves). Scenes with a map or more than kNearObstaclesFrom primitives; smaller ones are planned
/// on every obstacle at once. `planning` (optional) receives the scenario the last solve used.
inline constexpr std::size_t kNearObstaclesFrom = 32;
template <class M>
Plan plan_to_goal_near(const Scenario& sc, const State& x0, const Vec3& goal_load, Scenario* planning = nullptr,
                       int max_rounds = 8);
extern template Plan plan_to_goal_near<model::SlungFirstOrder>(const Scenario&, const State&, const Vec3&, Scenario*, int);
extern template Plan plan_to_goal_near<model::SlungTimeDelay>(const Scenario&, const State&, const Vec3&, Scenario*, int);

}  // namespace slung::plan
