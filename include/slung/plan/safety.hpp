#pragma once
// Safety constraints of the single-vehicle planner: vehicle/cable/load safety ellipsoids against
// obstacle ellipsoids (seed (2.16)-(2.22)), floor, thrust range and tilt limit. Every constraint
// is written c >= 0. Conventions: docs/collision.md.
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/model/first_order.hpp"

namespace slung::plan {

struct ObstacleEllipsoid {
  geometry::Ellipsoid ellipsoid;  // enclosing ellipsoid (+ margin)
  int source = 0;                 // index into Scenario::obstacles
};

class SafetyModel {
 public:
  SafetyModel(const Scenario& sc, const PlannerSettings& settings);

  /// 3 per obstacle (vehicle, cable, load) + 2 floor constraints (load, vehicle).
  int num_state() const { return 3 * static_cast<int>(obstacles_.size()) + 2; }
  /// thrust >= min, thrust <= max, cos(roll) cos(pitch) >= cos(max tilt).
  static constexpr int num_input() { return 3; }

  /// Values c[0..num_state) and, if grad != nullptr, their gradients with respect to x.
  void state_constraints(const model::State& x, double* c, model::State* grad) const;
  void input_constraints(const model::Input& u, double* c, model::Input* grad) const;

  const std::vector<ObstacleEllipsoid>& obstacles() const { return obstacles_; }
  MinkowskiMethod method() const { return method_; }
  void set_method(MinkowskiMethod m) { method_ = m; }

 private:
  std::vector<ObstacleEllipsoid> obstacles_;
  MinkowskiMethod method_;
  double r_vehicle_, h_vehicle_, r_cable_, half_cable_, r_load_, floor_;
  double f_min_, f_max_, cos_tilt_;
};

}  // namespace slung::plan
