#pragma once
// Second planning model of one multirotor with a slung load: seed (2.1) translational part with the
// time-delay force model (2.5)-(2.8): the horizontal components of the thrust vector follow the
// desired force vector with a pure delay gamma_h, replaced by its first-order Pade approximant; the
// vertical component follows without delay. Input: the desired force vector. Derivation, signs and
// the identification of gamma_h against the truth model: docs/model_time_delay.md.
// q = x_M - x_L (from the load up to the vehicle), |q| = l, as in first_order.hpp.
#include <algorithm>

#include <Eigen/Core>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"
#include "slung/solver/model.hpp"

namespace slung::model {

inline constexpr int kTdNx = 14;
inline constexpr int kTdNu = 3;
using TimeDelayState = Eigen::Matrix<double, kTdNx, 1>;
using TimeDelayInput = Eigen::Matrix<double, kTdNu, 1>;
using TimeDelayStateMatrix = Eigen::Matrix<double, kTdNx, kTdNx>;
using TimeDelayInputMatrix = Eigen::Matrix<double, kTdNx, kTdNu>;

/// Index of each block of the state x = [x_L(3) q(3) v_L(3) w(3) x_Fx x_Fy].
/// x_Fx, x_Fy [N] are the Pade states of (2.7), scaled so that they equal the delivered horizontal
/// force in steady state.
struct TdIdx {
  static constexpr int xL = 0, q = 3, vL = 6, w = 9, Fx = 12, Fy = 13;
};
/// Input u = [F_x,des, F_y,des, F_z,des]: desired thrust force vector in the world frame [N]
/// (seed (2.8); planned at zero yaw, and invariant to any constant yaw).
struct TdUIdx {
  static constexpr int Fx = 0, Fy = 1, Fz = 2;
};

/// Default horizontal delay gamma_h [s], identified against the truth model's flight controller
/// with default settings (20 ms setpoint delay, 500 Hz attitude loop) on circular force commands of
/// periods 5, 7.5 and 10 s (tests/unit/sim/time_delay_identification_test.cpp,
/// docs/model_time_delay.md). The scenario key vehicle.attitude_response.delay will override it.
inline constexpr double kDefaultHorizontalDelay = kDefaultAttitudeDelay;

struct TimeDelayParams {
  double mass_vehicle = 2.473;  // [kg]
  double mass_load = 0.152;     // [kg]
  double cable_length = 1.2;    // [m]
  double gravity = kDefaultGravity;
  double delay = kDefaultHorizontalDelay;  // [s] gamma_h, > 0
  /// Masses, cable length, gravity and vehicle.attitude_response.delay from the scenario.
  static TimeDelayParams from(const Scenario& sc);
};

/// Continuous dynamics xdot = f(x, u) and its analytic Jacobians. Immutable, shareable; no allocation.
class SlungTimeDelay : public solver::ModelSizes<kTdNx, kTdNu> {
 public:
  /// Throws InvalidInput for a non-positive delay, mass or cable length.
  explicit SlungTimeDelay(const TimeDelayParams& p);
  /// The model of a scenario (TimeDelayParams::from).
  static SlungTimeDelay from(const Scenario& sc) { return SlungTimeDelay(TimeDelayParams::from(sc)); }
  const TimeDelayParams& params() const { return p_; }

  /// Thrust force delivered by the vehicle, (2.8): F_xy = 2 x_Fxy - F_xy,des (the Pade output
  /// C x_F + D u with C = 2, D = -1), F_z = F_z,des. [N]
  static Vec3 force(const TimeDelayState& x, const TimeDelayInput& u);

  void dynamics(const TimeDelayState& x, const TimeDelayInput& u, TimeDelayState& xdot) const;
  void dynamics_jacobians(const TimeDelayState& x, const TimeDelayInput& u, TimeDelayState& xdot,
                          TimeDelayStateMatrix& A, TimeDelayInputMatrix& B) const;

  /// One RK4 step of length h (zero-order hold on u), and its exact Jacobians.
  void step(const TimeDelayState& x, const TimeDelayInput& u, double h, TimeDelayState& next) const;
  void step_jacobians(const TimeDelayState& x, const TimeDelayInput& u, double h, TimeDelayState& next,
                      TimeDelayStateMatrix& Ad, TimeDelayInputMatrix& Bd) const;
  /// One RK4 step (next, as step()) and its continuous extension of order 3 at the fractions
  /// theta[0..n) of the step (solver::rk4_step_dense), and the same with the exact Jacobians of
  /// next and of every out[j] (solver::rk4_step_dense_jacobians).
  void step_dense(const TimeDelayState& x, const TimeDelayInput& u, double h, int n, const double* theta,
                  TimeDelayState& next, TimeDelayState* out) const;
  void step_dense_jacobians(const TimeDelayState& x, const TimeDelayInput& u, double h, int n, const double* theta,
                            TimeDelayState& next, TimeDelayStateMatrix& Ad, TimeDelayInputMatrix& Bd,
                            TimeDelayState* out, TimeDelayStateMatrix* Aj, TimeDelayInputMatrix* Bj) const;

  /// Hover input [0, 0, (m_M + m_L) g].
  TimeDelayInput hover_input() const;
  /// State at rest with the load at x_L, the cable vertical and no horizontal force (x_F = 0).
  TimeDelayState rest_state(const Vec3& load_position) const;

  /// Cable tension magnitude implied by (x, u) (taut-cable model; negative = would go slack). [N]
  double tension(const TimeDelayState& x, const TimeDelayInput& u) const;
  /// Vehicle position x_L + q. [m]
  static Vec3 vehicle_position(const TimeDelayState& x) {
    return x.segment<3>(TdIdx::xL) + x.segment<3>(TdIdx::q);
  }
  /// Vehicle velocity v_L + w x q. [m/s]
  static Vec3 vehicle_velocity(const TimeDelayState& x);

  // The functions the slung-specific layers need (as SlungFirstOrder's).
  /// The thrust axis n = F / |F| of the delivered force, which depends on the input (the output of
  /// the Pade approximant has a direct term): dn_dtail with respect to (x_Fx, x_Fy), dn_du with
  /// respect to u. Without u (a terminal node) the hover input stands in. |F| ~ 0: n = e3.
  static constexpr bool kAxisFromInput = true;
  void thrust_axis(const TimeDelayState& x, const TimeDelayInput* u, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
                   Mat3* dn_du) const;
  /// The input whose steady state delivers F: F itself.
  TimeDelayInput input_for_force(const Vec3& F) const { return F; }
  /// Hover force tilted by (ax, ay) [rad] towards +x and +y (small angles).
  TimeDelayInput tilted_hover(double ax, double ay) const;
  /// Upper bound of |F| over a step from x under u: the delivered force moves on the segment from
  /// force(x, u) to u (F(t) = u + (F(0) - u) e^{-2t/gamma}), so the larger of the two norms.
  static double thrust_bound(const TimeDelayState& x, const TimeDelayInput& u) {
    return std::max(force(x, u).norm(), u.norm());
  }

 private:
  TimeDelayParams p_;
};

}  // namespace slung::model
