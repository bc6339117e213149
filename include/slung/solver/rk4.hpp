#pragma once
// The classical RK4 step of a continuous model xdot = f(x, u) (zero-order hold on u), with its
// exact Jacobians (chain rule through the four stages) and the order-3 continuous extension
// between the nodes ("dense output": the states at fractions theta of the step from the same
// four stages, no extra evaluation of f), written once for any ContinuousModel. The planner
// imposes its state constraints on those inter-node states (docs/planner.md). The first-order
// model keeps a hand-vectorized copy of the Jacobian chain (model/first_order.cpp, the planner's
// hot path); tests/unit/solver checks that both agree.
#include <concepts>

#include "slung/solver/model.hpp"

namespace slung::solver {

/// A model with continuous dynamics and their analytic Jacobians.
template <class M>
concept ContinuousModel = requires(const M& m, const typename M::State& x, const typename M::Input& u,
                                   typename M::State& xdot, typename M::StateMatrix& A, typename M::InputMatrix& B) {
  requires M::nx > 0 && M::nu > 0;
  m.dynamics(x, u, xdot);
  m.dynamics_jacobians(x, u, xdot, A, B);
};

/// Weights b_i(theta) of the order-3 continuous extension of the classical RK4 step,
/// x(t + theta h) ~ x + h sum_i b_i(theta) k_i: b_1 = theta - 3 theta^2/2 + 2 theta^3/3,
/// b_2 = b_3 = theta^2 - 2 theta^3/3, b_4 = -theta^2/2 + 2 theta^3/3 (b(1) = RK4's 1/6, 1/3, 1/3, 1/6).
inline void rk4_dense_weights(double theta, double b[4]) {
  const double t2 = theta * theta, t3 = t2 * theta;
  b[0] = theta - 1.5 * t2 + (2.0 / 3.0) * t3;
  b[1] = b[2] = t2 - (2.0 / 3.0) * t3;
  b[3] = -0.5 * t2 + (2.0 / 3.0) * t3;
}

/// One RK4 step (next) and the dense states out[j] at the fractions theta[0..n).
template <ContinuousModel M>
void rk4_step_dense(const M& m, const typename M::State& x, const typename M::Input& u, double h, int n,
                    const double* theta, typename M::State& next, typename M::State* out) {
  typename M::State k1, k2, k3, k4;
  m.dynamics(x, u, k1);
  m.dynamics(x + 0.5 * h * k1, u, k2);
  m.dynamics(x + 0.5 * h * k2, u, k3);
  m.dynamics(x + h * k3, u, k4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  for (int j = 0; j < n; ++j) {
    double b[4];
    rk4_dense_weights(theta[j], b);
    out[j] = x + h * (b[0] * k1 + b[1] * k2 + b[2] * k3 + b[3] * k4);
  }
}

/// rk4_step_dense() with the exact Jacobians of next (Ad, Bd) and of every out[j] (Aj[j], Bj[j]):
/// dk_i/dx = A_i (I + c dk_{i-1}/dx), dk_i/du = B_i + c A_i dk_{i-1}/du, c = h/2, h/2, h.
template <ContinuousModel M>
void rk4_step_dense_jacobians(const M& m, const typename M::State& x, const typename M::Input& u, double h, int n,
                              const double* theta, typename M::State& next, typename M::StateMatrix& Ad,
                              typename M::InputMatrix& Bd, typename M::State* out, typename M::StateMatrix* Aj,
                              typename M::InputMatrix* Bj) {
  using SM = typename M::StateMatrix;
  using IM = typename M::InputMatrix;
  typename M::State k1, k2, k3, k4;
  SM A1, A2, A3, A4, D1, D2, D3, D4;
  IM B1, B2, B3, B4, E1, E2, E3, E4;
  m.dynamics_jacobians(x, u, k1, A1, B1);
  m.dynamics_jacobians(x + 0.5 * h * k1, u, k2, A2, B2);
  m.dynamics_jacobians(x + 0.5 * h * k2, u, k3, A3, B3);
  m.dynamics_jacobians(x + h * k3, u, k4, A4, B4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  D1 = A1;
  E1 = B1;
  D2 = A2;
  D2.noalias() += (0.5 * h) * A2 * D1;
  E2 = B2;
  E2.noalias() += (0.5 * h) * A2 * E1;
  D3 = A3;
  D3.noalias() += (0.5 * h) * A3 * D2;
  E3 = B3;
  E3.noalias() += (0.5 * h) * A3 * E2;
  D4 = A4;
  D4.noalias() += h * A4 * D3;
  E4 = B4;
  E4.noalias() += h * A4 * E3;
  Ad = SM::Identity() + (h / 6.0) * (D1 + 2.0 * D2 + 2.0 * D3 + D4);
  Bd = (h / 6.0) * (E1 + 2.0 * E2 + 2.0 * E3 + E4);
  for (int j = 0; j < n; ++j) {
    double b[4];
    rk4_dense_weights(theta[j], b);
    out[j] = x + h * (b[0] * k1 + b[1] * k2 + b[2] * k3 + b[3] * k4);
    Aj[j] = SM::Identity() + h * (b[0] * D1 + b[1] * D2 + b[2] * D3 + b[3] * D4);
    Bj[j] = h * (b[0] * E1 + b[1] * E2 + b[2] * E3 + b[3] * E4);
  }
}

}  // namespace slung::solver
