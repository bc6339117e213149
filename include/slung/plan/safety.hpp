#pragma once
// Safety constraints of the single-vehicle planner: vehicle/cable/load safety ellipsoids against
// obstacle ellipsoids (seed (2.16)-(2.22)), floor, thrust range and tilt limit. Every constraint
// is written c >= 0. Conventions: docs/collision.md.
#include <algorithm>
#include <cmath>
#include <string_view>
#include <type_traits>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/geometry/point_tree.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"

namespace slung::plan {

struct ObstacleEllipsoid {
  geometry::Ellipsoid ellipsoid;  // enclosing ellipsoid (+ margin)
  int source = 0;                 // index into Scenario::obstacles
  // Far-field bound (SafetyModel::far_field, docs/collision.md): for every rho in [rho_min, rho_max],
  // Qhat(rho) <= alpha I + beta Qo with alpha = (1 + rho_max) s_max^2, beta = 1 + 1/rho_min, so
  // p' Qhat^-1 p >= sum_i (V'p)_i^2 / (alpha + beta o_i) with Qo = V diag(o) V'.
  Mat3 axes = Mat3::Identity();   // V
  Vec3 eig = Vec3::Ones();        // o [m^2]
  double sqrt_eig_max = 1.0, eig_min = 1.0;
  double rho_tr[3] = {1, 1, 1};   // trace-minimizing rho per body (vehicle, cable, load)
  // The bound for every admissible rho (no narrowing), per body: 1 / (alpha + beta o_i) and
  // 1 / sqrt(min_i (alpha + beta o_i)). Cheap first test.
  Vec3 inv_w[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  double inv_sqrt_wmin[3] = {0, 0, 0};
};

/// Margins of the time-delay model's force limits (docs/model_time_delay.md): with a = 2 / gamma_h
/// the Pade pole makes a dt ~ 0.8 at dt = 0.05 s, where the RK4 step's x_F differs from the 0.01 s
/// re-integration that `slung plan` writes (and the dense check reads) by ~0.3 % of the step's
/// force change (0.1 deg of tilt on the gap example without the margin).
inline constexpr double kTimeDelayTiltMargin = 0.5 * 3.14159265358979323846 / 180.0;  // [rad]
inline constexpr double kTimeDelayThrustMargin = 0.01;                                // of thrust_max

/// The tilt limit on the commanded attitude [rad], shared by the planner and the MPC. First-order
/// model: the cone roll~_des^2 + pitch~_des^2 <= t^2 on the setpoints with
/// t = max_tilt min(1, -A_h/B_h) (the attitude settles at -B_h/A_h times its setpoint, so this keeps
/// the attitude itself within max_tilt). Time-delay model: the cone on the desired and the
/// delivered force, t = max_tilt - kTimeDelayTiltMargin.
inline double tilt_setpoint_limit(const Scenario& sc) {
  if (sc.vehicle.attitude_model == AttitudeModel::TimeDelay) return sc.vehicle.max_tilt - kTimeDelayTiltMargin;
  return sc.vehicle.max_tilt * std::min(1.0, -sc.vehicle.attitude_a / sc.vehicle.attitude_b);
}
/// The largest thrust the planner and the MPC command [N]: thrust_max, less the time-delay
/// model's margin. `thrust_max` as the parser fills it (> thrust_min).
inline double thrust_command_limit(const Scenario& sc, double thrust_max) {
  return sc.vehicle.attitude_model == AttitudeModel::TimeDelay ? (1.0 - kTimeDelayThrustMargin) * thrust_max
                                                               : thrust_max;
}

/// The scenario, after checking what model M needs of it beyond the settings tables: the
/// time-delay model's delay against the solver's step `dt` (named `dt_key`; check_delay_step).
template <class M>
const Scenario& checked_for_model(const Scenario& sc, double dt, std::string_view dt_key) {
  if constexpr (std::is_same_v<M, model::SlungTimeDelay>) check_delay_step(sc.vehicle.attitude_delay, dt, dt_key);
  return sc;
}

/// The diagonal weights of model M from a settings struct S (PlannerSettings or
/// ControllerSettings): q_diag, l_diag, r_diag for the first-order model, time_delay_q_diag...
/// for the time-delay model.
template <class M, class S>
void model_weights(const S& s, model::State& Q, model::State& L, model::Input& R) {
  constexpr bool td = std::is_same_v<M, model::SlungTimeDelay>;
  const auto& q = td ? s.time_delay_q_diag : s.q_diag;
  const auto& l = td ? s.time_delay_l_diag : s.l_diag;
  const auto& r = td ? s.time_delay_r_diag : s.r_diag;
  for (int i = 0; i < model::kNx; ++i) {
    Q(i) = q[i];
    L(i) = l[i];
  }
  for (int i = 0; i < model::kNu; ++i) R(i) = r[i];
}

/// The time-delay model's jump term 0.5 w |u_xy - x_F|^2: the jump of the Pade output
/// F - x_F = x_F - u_xy that a change of the input causes at once (the approximant's inverse
/// response, which the real vehicle does not have; docs/model_time_delay.md). Its value, and
/// its exact gradient and Hessian times dt added to a stage expansion e (lx, lu, lxx, luu, lux).
inline double time_delay_jump(double w, const model::State& x, const model::Input& u) {
  return 0.5 * w * (u.head<2>() - x.tail<2>()).squaredNorm();
}
template <class Expansion>
void add_time_delay_jump(double w, double dt, const model::State& x, const model::Input& u, Expansion& e) {
  if (!(w > 0.0)) return;
  const Eigen::Vector2d d = dt * w * (u.head<2>() - x.tail<2>());
  e.lu.template head<2>() += d;
  e.lx.template tail<2>() -= d;
  e.luu.template topLeftCorner<2, 2>().diagonal().array() += dt * w;
  e.lxx.template bottomRightCorner<2, 2>().diagonal().array() += dt * w;
  e.lux.template topRightCorner<2, 2>().diagonal().array() -= dt * w;
}

/// The vehicle's thrust axis as a function of state and (for some models) input: the axis of its
/// safety spheroid. A model M supplies it through M::thrust_axis (ModelThrustAxis<M>).
class ThrustAxis {
 public:
  virtual ~ThrustAxis() = default;
  /// n and its derivatives with respect to the last two state entries and the input (dn_du zero
  /// when !from_input()); u may be null (a terminal node).
  virtual void axis(const model::State& x, const model::Input* u, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
                    Mat3* dn_du) const = 0;
  virtual bool from_input() const = 0;
};
template <class M>
class ModelThrustAxis final : public ThrustAxis {
 public:
  explicit ModelThrustAxis(const M& m) : m_(m) {}
  void axis(const model::State& x, const model::Input* u, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
            Mat3* dn_du) const override {
    m_.thrust_axis(x, u, n, dn_dtail, dn_du);
  }
  bool from_input() const override { return M::kAxisFromInput; }

 private:
  const M& m_;
};

/// Smallest thrust [N] for which the planning model's cable tension at state x is >= t_min:
/// T is affine in f, T = m_L/(m_M + m_L) [f n.q^ + m_M (|q| |w|^2 - (w.q)^2/|q|)]; -inf when the
/// thrust direction does not pull the cable (n.q^ <= 0: no thrust gives the tension).
double thrust_for_tension(const model::State& x, double t_min, double mass_vehicle, double mass_load);

/// The z range [z_lo, z_hi] the system flies in, to which boxes and cylinders are cut before
/// their enclosing ellipsoids are taken: the world's, else from the floor to 10 m or to the higher
/// of start and goal plus the cable length plus 5 m.
void flight_slab(const Scenario& sc, double& z_lo, double& z_hi);

/// Far-field relevance of an obstacle ellipsoid (with the margin) whose eigenvalues lie in
/// [o_min, o_max] and whose trace lies in [tr_min, tr_max], for the body spheroids b (semi-axes
/// rs[b] across, hs[b] along: vehicle r, h/2; cable r_C, l/2; load r_L, r_L) and the Minkowski
/// method `method`: g[b] is the
/// distance from body b's centre beyond which the far-field lower bound of its constraint
/// (docs/collision.md, with the rho range the method can take) exceeds `near_active`, for any
/// attitude and cable direction. relevance_radius (near_obstacles.hpp) adds the bodies' offsets
/// from the cable's midpoint.
void relevance_distances(const double rs[3], const double hs[3], MinkowskiMethod method, double near_active,
                         double o_min, double o_max, double tr_min, double tr_max, double g[3]);

class SafetyModel {
 public:
  /// `axis` (must outlive the model; null: the first-order model's, from roll~ and pitch~).
  SafetyModel(const Scenario& sc, const PlannerSettings& settings, const ThrustAxis* axis = nullptr);

  /// 3 per obstacle (vehicle, cable, load) + 2 floor constraints (load, vehicle).
  int num_state() const { return 3 * static_cast<int>(obstacles_.size()) + 2; }
  /// thrust >= min, thrust <= max, roll^2 + pitch^2 <= (max tilt)^2 on the setpoints.
  static constexpr int num_input() { return 3; }

  /// Values c[0..num_state) and, if grad != nullptr, their gradients with respect to x.
  /// With `lambda` (the multipliers of these constraints), an obstacle pair whose multiplier is
  /// zero and that is far enough for a cheap lower bound of c to be positive is not evaluated:
  /// c receives that positive lower bound and a zero gradient
  /// (exactly what the augmented Lagrangian needs: such a term is inactive).
  /// `skip_above`: the lower bound must exceed this (>= 0) for the pair to be skipped.
  void state_constraints(const model::State& x, double* c, model::State* grad,
                         const double* lambda = nullptr, double skip_above = 0.0) const {
    state_constraints(x, nullptr, c, grad, nullptr, lambda, skip_above);
  }
  /// The same with the input of the stage, on which the vehicle's axis may depend
  /// (ThrustAxis::from_input; u null: none known), and if grad_u != nullptr the gradients with
  /// respect to u (zero unless the axis depends on it).
  void state_constraints(const model::State& x, const model::Input* u, double* c, model::State* grad,
                         model::Input* grad_u, const double* lambda = nullptr, double skip_above = 0.0) const;
  /// Whether the state constraints depend on the stage's input (the vehicle axis does).
  bool input_dependent() const { return axis_->from_input(); }
  void input_constraints(const model::Input& u, double* c, model::Input* grad) const;
  /// Minimum cable tension, a constraint on state and input together (docs/planner.md):
  /// c = (T(x, u) - T_min) / (m_L g) >= 0 with the taut-cable tension of the planning model,
  /// T = m_L/(m_M + m_L) [f n.q^ + m_M (|q| |w|^2 - (w.q)^2/|q|)] (SlungFirstOrder::tension) and
  /// T_min = planner.min_tension_ratio m_L g. Gradients with respect to x and u if non-null.
  double tension_constraint(const model::State& x, const model::Input& u, model::State* gx, model::Input* gu) const;
  /// Cable tension T(x, u) of the planning model [N].
  double tension(const model::State& x, const model::Input& u) const;
  /// Diagonal of -Hess c_j of input constraint j (its Hessian is diagonal): zero for the linear
  /// thrust bounds, (0, 1/t, 1/t) for the concave tilt bound.
  model::Input input_curvature(int j) const {
    return j == 2 ? model::Input(0.0, 1.0 / tilt_input_, 1.0 / tilt_input_) : model::Input::Zero();
  }

  /// True when every state constraint is certified positive for all states reachable from x within
  /// `horizon` seconds under the constant input u (thrust u_f): the body centres move at most
  /// D = 1.5 (|v| T + a_max T^2 / 2) (a_max from the model: |w'| <= |q| f / (m_M l^2) and the pendulum
  /// terms), and the far-field ellipsoidal bound still holds at distance D. The planner then skips
  /// the inter-node constraint states of that stage (their augmented terms are exactly zero when
  /// their multipliers are zero). `c_lower` receives a positive lower bound of those constraints.
  bool certified_clear(const model::State& x, const model::Input& u, double horizon, double& c_lower) const {
    return certified_clear_thrust(x, std::abs(u(0)), horizon, c_lower);
  }
  /// The same for any model, given an upper bound of the thrust magnitude over the interval
  /// (M::thrust_bound).
  bool certified_clear_thrust(const model::State& x, double thrust_bound, double horizon, double& c_lower) const;

  /// The time-delay model's stage constraints (docs/model_time_delay.md), c >= 0 like the others,
  /// with F = force(x, u): u_z >= f_min, |u| <= f_max, the tilt cone on u, |F| <= f_max, the tilt
  /// cone on F, and the minimum tension. The delivered force moves on the segment from F(x_k, u_k)
  /// to u_k during a step, so the convex limits at both ends hold along it; u and F share their
  /// bounds (thrust_command_limit, tilt_setpoint_limit), so that u = x_F (then F = x_F) is feasible
  /// from any state whose Pade state is within them. Values c[0..6), gradients gx, gu (null:
  /// none). Tilt cones as sin(t - angle), which reads as an angle near the bound.
  static constexpr int kTimeDelayStage = 6;
  void time_delay_stage(const model::State& x, const model::Input& u, double* c, model::State* gx,
                        model::Input* gu) const;
  /// Cable tension of the time-delay model with the delivered force F [N] (as tension()).
  double tension_of_force(const model::State& x, const Vec3& F) const;

  const std::vector<ObstacleEllipsoid>& obstacles() const { return obstacles_; }
  MinkowskiMethod method() const { return method_; }
  void set_method(MinkowskiMethod m);

  // ---- Culling per stage (docs/maps.md) ---------------------------------------------------------
  // Each obstacle has a relevance radius around the cable's midpoint (relevance_distances, with
  // this model's method and near_active): beyond it every one of its three constraints is
  // > near_active whatever the attitude and the cable's direction, so that with a zero multiplier
  // its augmented term, gradient and curvature are exactly zero. The planner (AlCost) evaluates at
  // each state only the obstacles found within their radius through k-d trees of the ellipsoids'
  // centres (one per class of radii) and those whose multipliers are nonzero; the others keep a
  // positive stand-in value. The plan is the same as with every obstacle evaluated (tested).
  /// Whether the planner built on this model culls per stage (default: more than
  /// planner.stage_culling_from obstacles). Builds the index on first use. Set before a solve.
  void set_stage_culling(bool on);
  bool stage_culling() const { return cull_; }
  /// Writes into `ids` (room for num obstacles) the obstacles whose relevance radius, times
  /// `scale` (1; tests pass less to show that the check can fail), reaches the cable's midpoint of
  /// x; returns their count. Unsorted. No allocation. Needs stage_culling().
  int near_obstacles(const model::State& x, int* ids, double scale = 1.0) const;
  /// state_constraints() of the obstacles ids[0..n) only (the same values and gradients as the
  /// full call gives them, in c[3 i .. 3 i + 2]) and of the floor; other slots are not written.
  void state_constraints_of(const int* ids, int n, const model::State& x, const model::Input* u, double* c,
                            model::State* grad, model::Input* grad_u, const double* lambda, double skip_above) const;
  /// certified_clear_thrust() evaluating only the obstacles that the motion bound can bring within
  /// reach (the others pass its test whatever their geometry): the same answer; c_lower is a
  /// positive lower bound too (of fewer pairs). `ids`: scratch for num obstacles. Needs
  /// stage_culling(). `scale` as for near_obstacles().
  bool certified_clear_near(const model::State& x, double thrust_bound, double horizon, double& c_lower, int* ids,
                            double scale = 1.0) const;

 private:
  std::vector<ObstacleEllipsoid> obstacles_;
  MinkowskiMethod method_;
  double r_vehicle_, h_vehicle_, r_cable_, half_cable_, r_load_, floor_;
  double f_min_, f_max_, tilt_input_;
  double m_vehicle_ = 2.473, m_total_ = 2.625, cable_length_ = 1.2, gravity_ = 9.81;
  double m_load_ = 0.152, tension_min_ = 0.0;
  const ThrustAxis* axis_ = nullptr;
  // Semi-axes of the body spheroids (vehicle, cable, load): largest and smallest.
  double s_max_[3] = {0, 0, 0}, s_min_[3] = {0, 0, 0};
  /// Lower bound of ||p'||_{Qhat^-1} over every p' within `reach` of p (pt = V'p) and every body
  /// axis, for body b against `ob`, with the directional method's rho narrowed from p; when it is
  /// <= 0 the bound says nothing.
  double far_field(const ObstacleEllipsoid& ob, int b, const Vec3& pt, double reach) const;
  /// The same at p itself (reach 0), squared: a lower bound of p' Qhat^-1 p (directional method).
  double far_field_sq(const ObstacleEllipsoid& ob, int b, const Vec3& pt) const;
  void set_global_bound(ObstacleEllipsoid& oe) const;
  template <class Ids>
  void constraints_over(const Ids& ids, const model::State& x, const model::Input* u, double* c, model::State* grad,
                        model::Input* grad_u, const double* lambda, double skip_above) const;
  /// The motion bounds of certified_clear_thrust: D per body, and the floor's lower bound.
  void motion_bounds(const model::State& x, double f, double T, double D[3], double& floor_lb) const;
  /// The test of certified_clear_thrust for one obstacle; lowers lo.
  bool pair_clear(const ObstacleEllipsoid& ob, const model::State& x, const double D[3], double& lo) const;
  void build_index();
  // Culling per stage: per obstacle, the relevance distances (vehicle and load: from their
  // centres, cable: from the midpoint), and the certification's radius terms A (largest sqrt of
  // the global bound's denominators) and B (A / their smallest sqrt); per class of radii a tree.
  struct CullClass {
    double g_vl = 0.0, g_c = 0.0, a = 0.0, b = 0.0;  // largest of the class
    std::vector<int> ids;
    geometry::PointTree tree;
  };
  bool cull_ = false, indexed_ = false;
  double near_active_ = 0.0;
  std::vector<double> g_vl_, g_c_, cert_a_, cert_b_;
  std::vector<CullClass> classes_;

  /// The directional rho range for ||p||_Qo / |p| in [t_lo, t_hi] (t_lo <= 0: unknown).
  void directional_range(const ObstacleEllipsoid& ob, int b, double t_lo, double t_hi, double& rho_min,
                         double& rho_max) const;
};

}  // namespace slung::plan
