#pragma once
// What the solvers need of a model: fixed sizes, the state and input types, and one discrete step
// with its Jacobians — the dynamics half of an "action model" in Crocoddyl's sense (the cost half
// is a TrajectoryCost, slung/solver/ilqr.hpp). A model is an immutable value; the solvers keep
// their own workspaces, so one model can be shared by several solvers and threads.
#include <concepts>

#include <Eigen/Core>

namespace slung::solver {

/// The matrix types of a model with Nx states and Nu inputs (a model may derive from it).
template <int Nx, int Nu>
struct ModelSizes {
  static constexpr int nx = Nx;
  static constexpr int nu = Nu;
  using State = Eigen::Matrix<double, Nx, 1>;
  using Input = Eigen::Matrix<double, Nu, 1>;
  using StateMatrix = Eigen::Matrix<double, Nx, Nx>;
  using InputMatrix = Eigen::Matrix<double, Nx, Nu>;
  using InputStateMatrix = Eigen::Matrix<double, Nu, Nx>;
  using InputSquare = Eigen::Matrix<double, Nu, Nu>;
};

/// A discrete-time model x+ = F(x, u; h): `step` (zero-order hold on u over h) and
/// `step_jacobians` (the same next state up to rounding, and dF/dx, dF/du; the solvers use its
/// Jacobians only), and an input to start from.
template <class M>
concept DynamicsModel = requires(const M& m, const typename M::State& x, const typename M::Input& u, double h,
                                 typename M::State& next, typename M::StateMatrix& A, typename M::InputMatrix& B) {
  requires M::nx > 0 && M::nu > 0;
  m.step(x, u, h, next);
  m.step_jacobians(x, u, h, next, A, B);
  { m.hover_input() } -> std::convertible_to<typename M::Input>;
};

}  // namespace slung::solver
