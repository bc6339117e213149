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
  // Far-field bound (vehicle, cable, load): Qhat <= alpha I + beta Qo for every rho the method can
  // choose, so p' Qhat^-1 p >= sum_i (V'p)_i^2 / (alpha + beta o_i) with Qo = V diag(o) V'.
  Mat3 axes = Mat3::Identity();   // V
  Vec3 eig = Vec3::Ones();        // o [m^2]
  double alpha[3] = {0, 0, 0}, beta[3] = {0, 0, 0};
  Vec3 inv_w[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};  // 1 / (alpha + beta o_i) per body
};

class SafetyModel {
 public:
  SafetyModel(const Scenario& sc, const PlannerSettings& settings);

  /// 3 per obstacle (vehicle, cable, load) + 2 floor constraints (load, vehicle).
  int num_state() const { return 3 * static_cast<int>(obstacles_.size()) + 2; }
  /// thrust >= min, thrust <= max, roll^2 + pitch^2 <= (max tilt)^2 on the setpoints.
  static constexpr int num_input() { return 3; }

  /// Values c[0..num_state) and, if grad != nullptr, their gradients with respect to x.
  /// With `lambda` (the multipliers of these constraints), an obstacle pair whose multiplier is
  /// zero and that is far enough for a cheap lower bound of c to be positive is not evaluated:
  /// c receives that positive lower bound and a zero gradient
  /// (exactly what the augmented Lagrangian needs: such a term is inactive).
  void state_constraints(const model::State& x, double* c, model::State* grad,
                         const double* lambda = nullptr) const;
  void input_constraints(const model::Input& u, double* c, model::Input* grad) const;

  const std::vector<ObstacleEllipsoid>& obstacles() const { return obstacles_; }
  MinkowskiMethod method() const { return method_; }
  void set_method(MinkowskiMethod m) { method_ = m; }

 private:
  std::vector<ObstacleEllipsoid> obstacles_;
  MinkowskiMethod method_;
  double r_vehicle_, h_vehicle_, r_cable_, half_cable_, r_load_, floor_;
  double f_min_, f_max_, tilt_input_;
};

}  // namespace slung::plan
