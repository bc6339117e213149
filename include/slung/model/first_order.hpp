#pragma once
// Planning/control model of one multirotor with a slung load: seed (2.1) translational part with
// the first-order attitude response (2.9), state/input of (2.13). Derivation and sign conventions:
// docs/model.md. q = x_M - x_L (from the load up to the vehicle), |q| = l.
#include <cmath>

#include <Eigen/Core>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"
#include "slung/solver/model.hpp"

namespace slung::model {

inline constexpr int kNx = 14;
inline constexpr int kNu = 3;
using State = Eigen::Matrix<double, kNx, 1>;
using Input = Eigen::Matrix<double, kNu, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNx, kNu>;

/// Index of each block of the state x = [x_L(3) q(3) v_L(3) w(3) roll~ pitch~].
struct Idx {
  static constexpr int xL = 0, q = 3, vL = 6, w = 9, roll = 12, pitch = 13;
};
/// Input u = [f, roll~_des, pitch~_des]: thrust [N] and yaw-compensated attitude setpoints [rad].
struct UIdx {
  static constexpr int f = 0, roll = 1, pitch = 2;
};

struct FirstOrderParams {
  double mass_vehicle = 2.473;  // [kg]
  double mass_load = 0.152;     // [kg]
  double cable_length = 1.2;    // [m]
  double gravity = kDefaultGravity;
  double a = -7.904;            // [1/s] A_h
  double b = 7.979;             // [1/s] B_h
  static FirstOrderParams from(const Scenario& sc);
};

/// Thrust direction n = R~ e3 with R~ = R_y(pitch~) R_x(roll~), seed (2.10):
/// n = [sin(pitch) cos(roll), -sin(roll), cos(pitch) cos(roll)].
Vec3 thrust_direction(double roll, double pitch);
/// Inverse of thrust_direction for a unit vector n (n_z > 0).
void roll_pitch_from_direction(const Vec3& n, double& roll, double& pitch);

/// Weights b_i(theta) of the order-3 continuous extension of the classical RK4 step,
/// x(t + theta h) ~ x + h sum_i b_i(theta) k_i: b_1 = theta - 3 theta^2/2 + 2 theta^3/3,
/// b_2 = b_3 = theta^2 - 2 theta^3/3, b_4 = -theta^2/2 + 2 theta^3/3 (b(1) = RK4's 1/6, 1/3, 1/3, 1/6).
void dense_weights(double theta, double b[4]);

/// Continuous dynamics xdot = f(x, u) and its analytic Jacobians. Immutable, shareable; no allocation.
class SlungFirstOrder : public solver::ModelSizes<kNx, kNu> {
 public:
  explicit SlungFirstOrder(const FirstOrderParams& p);
  /// The model of a scenario (FirstOrderParams::from).
  static SlungFirstOrder from(const Scenario& sc) { return SlungFirstOrder(FirstOrderParams::from(sc)); }
  const FirstOrderParams& params() const { return p_; }

  void dynamics(const State& x, const Input& u, State& xdot) const;
  void dynamics_jacobians(const State& x, const Input& u, State& xdot, StateMatrix& A, InputMatrix& B) const;

  /// One RK4 step of length h (zero-order hold on u), and its exact Jacobians.
  void step(const State& x, const Input& u, double h, State& next) const;
  void step_jacobians(const State& x, const Input& u, double h, State& next, StateMatrix& Ad, InputMatrix& Bd) const;
  /// One RK4 step (next, bitwise as step()) and its continuous extension of order 3 at the
  /// fractions theta[0..n) of the step: out[j] = x + h sum_i b_i(theta_j) k_i with the stages k_i
  /// of the step (dense_weights), so the states between the nodes cost no extra evaluation of f.
  void step_dense(const State& x, const Input& u, double h, int n, const double* theta, State& next,
                  State* out) const;
  /// step_dense() with the exact Jacobians of next (Ad, Bd, as step_jacobians()) and of every
  /// out[j] with respect to (x, u) (Aj[j], Bj[j]).
  void step_dense_jacobians(const State& x, const Input& u, double h, int n, const double* theta, State& next,
                            StateMatrix& Ad, InputMatrix& Bd, State* out, StateMatrix* Aj, InputMatrix* Bj) const;

  /// Hover input (m_M + m_L) g, 0, 0 = u_des of (2.14).
  Input hover_input() const;
  /// State at rest with the load at x_L and the cable vertical.
  State rest_state(const Vec3& load_position) const;

  /// Cable tension magnitude implied by (x, u) (taut-cable model; negative = would go slack). [N]
  double tension(const State& x, const Input& u) const;
  /// Vehicle position x_L + q. [m]
  static Vec3 vehicle_position(const State& x) { return x.segment<3>(Idx::xL) + x.segment<3>(Idx::q); }
  /// Vehicle velocity v_L + w x q. [m/s]
  static Vec3 vehicle_velocity(const State& x);

  // What the slung-specific layers (planner constraints, MPC limits, closed loop) need of a
  // model beyond its dynamics; the time-delay model has the same functions (docs/architecture.md).
  /// The vehicle's thrust axis n (the axis of its safety spheroid): here a state, n(roll~, pitch~).
  /// dn_dtail: its derivative with respect to the last two state entries (roll~, pitch~); an axis
  /// that depends on the input would also give dn_du (kAxisFromInput).
  static constexpr bool kAxisFromInput = false;
  static void thrust_axis(const State& x, const Input* u, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
                          Mat3* dn_du);
  /// The input whose steady state delivers the force F: thrust |F| and the attitude setpoints of
  /// its direction divided by the response's static gain -b/a, each within +-0.6 rad.
  Input input_for_force(const Vec3& F) const;
  /// Hover thrust with the thrust axis tilted by (ax, ay) [rad] towards +x and +y (small angles).
  Input tilted_hover(double ax, double ay) const;
  /// Upper bound of the delivered thrust magnitude over a step from x under u (zero-order hold).
  static double thrust_bound(const State& x, const Input& u) { return std::abs(u(UIdx::f)); }

 private:
  FirstOrderParams p_;
};

}  // namespace slung::model
