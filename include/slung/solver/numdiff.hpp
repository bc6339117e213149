#pragma once
// Finite-difference checks of what a solver is given (Crocoddyl's NumDiff idea): the Jacobians of
// a DynamicsModel's step and the gradients of a TrajectoryCost's stage and terminal expansions,
// each against central differences of the values the same object returns. Used by the tests on
// every model and cost of the project (tests/unit/solver/numdiff_test.cpp).
#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "slung/solver/ilqr.hpp"

namespace slung::solver::numdiff {

/// Largest |analytic - numeric| / (1 + |numeric|) over the entries.
template <class A, class B>
double rel_error(const A& analytic, const B& numeric) {
  return ((analytic - numeric).array().abs() / (1.0 + numeric.array().abs())).maxCoeff();
}

/// Central differences of a function g of a fixed-size vector v (g returns a vector or a number):
/// column i is (g(v + eps e_i) - g(v - eps e_i)) / (2 eps).
template <class Out, class Vec, class G>
Out central_difference(const Vec& v, double eps, G&& g) {
  Out d;
  for (int i = 0; i < Vec::RowsAtCompileTime; ++i) {
    Vec a = v, b = v;
    a[i] += eps;
    b[i] -= eps;
    d.col(i) = (g(a) - g(b)) / (2 * eps);
  }
  return d;
}

struct StepErrors {
  double dx = 0.0;  // of dF/dx
  double du = 0.0;  // of dF/du
  double next = 0.0;  // step_jacobians' next state vs step's (rounding only)
};

/// step_jacobians(x, u, h) against central differences of step() with increment eps.
template <DynamicsModel M>
StepErrors check_step(const M& m, const typename M::State& x, const typename M::Input& u, double h,
                      double eps = 1e-6) {
  using State = typename M::State;
  State next, nj;
  typename M::StateMatrix A;
  typename M::InputMatrix B;
  m.step(x, u, h, next);
  m.step_jacobians(x, u, h, nj, A, B);
  const auto step_x = [&](const State& xi) { State n; m.step(xi, u, h, n); return n; };
  const auto step_u = [&](const typename M::Input& ui) { State n; m.step(x, ui, h, n); return n; };
  return {rel_error(A, central_difference<typename M::StateMatrix>(x, eps, step_x)),
          rel_error(B, central_difference<typename M::InputMatrix>(u, eps, step_u)),
          (next - nj).cwiseAbs().maxCoeff()};
}

/// For a model with dense output (step_dense / step_dense_jacobians, solver/rk4.hpp): the
/// Jacobians of the state at fraction theta of the step against central differences of
/// step_dense(). Returns the larger of the two relative errors (x, u).
template <DynamicsModel M>
double check_dense(const M& m, const typename M::State& x, const typename M::Input& u, double h, double theta,
                   double eps = 1e-6) {
  using State = typename M::State;
  State next, out;
  typename M::StateMatrix Ad, Aj;
  typename M::InputMatrix Bd, Bj;
  m.step_dense_jacobians(x, u, h, 1, &theta, next, Ad, Bd, &out, &Aj, &Bj);
  const auto dense_x = [&](const State& xi) { State n, o; m.step_dense(xi, u, h, 1, &theta, n, &o); return o; };
  const auto dense_u = [&](const typename M::Input& ui) { State n, o; m.step_dense(x, ui, h, 1, &theta, n, &o); return o; };
  return std::max(rel_error(Aj, central_difference<typename M::StateMatrix>(x, eps, dense_x)),
                  rel_error(Bj, central_difference<typename M::InputMatrix>(u, eps, dense_u)));
}

struct CostErrors {
  double lx = 0.0, lu = 0.0;  // gradients against differences of the value
  double symmetry = 0.0;      // of the stage Hessian [lxx lux'; lux luu]
  double min_eigenvalue = 0.0;  // of that Hessian (Gauss-Newton: >= 0 up to rounding)
};

/// Stage k's expansion against central differences of cost.stage(k, ., .).
template <DynamicsModel M>
CostErrors check_stage(const TrajectoryCost<M>& cost, int k, const typename M::State& x, const typename M::Input& u,
                       double eps = 1e-6) {
  StageExpansion<M> e;
  cost.stage_expansion(k, x, u, e);
  // Gradients as 1-row Jacobians (transposed): differences of the scalar stage cost.
  using RowX = Eigen::Matrix<double, 1, M::nx>;
  using RowU = Eigen::Matrix<double, 1, M::nu>;
  const auto lx = [&](const typename M::State& xi) { return Eigen::Matrix<double, 1, 1>(cost.stage(k, xi, u)); };
  const auto lu = [&](const typename M::Input& ui) { return Eigen::Matrix<double, 1, 1>(cost.stage(k, x, ui)); };
  const typename M::State gx = central_difference<RowX>(x, eps, lx).transpose();
  const typename M::Input gu = central_difference<RowU>(u, eps, lu).transpose();
  Eigen::Matrix<double, M::nx + M::nu, M::nx + M::nu> H;
  H.template topLeftCorner<M::nx, M::nx>() = e.lxx;
  H.template topRightCorner<M::nx, M::nu>() = e.lux.transpose();
  H.template bottomLeftCorner<M::nu, M::nx>() = e.lux;
  H.template bottomRightCorner<M::nu, M::nu>() = e.luu;
  CostErrors r;
  r.lx = rel_error(e.lx, gx);
  r.lu = rel_error(e.lu, gu);
  r.symmetry = (H - H.transpose()).cwiseAbs().maxCoeff();
  const Eigen::Matrix<double, M::nx + M::nu, M::nx + M::nu> Hs = 0.5 * (H + H.transpose());
  r.min_eigenvalue = Eigen::SelfAdjointEigenSolver<decltype(H)>(Hs, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  return r;
}

/// The terminal gradient against central differences of cost.terminal(.).
template <DynamicsModel M>
double check_terminal(const TrajectoryCost<M>& cost, const typename M::State& x, double eps = 1e-6) {
  typename M::State vx;
  typename M::StateMatrix vxx;
  cost.terminal_expansion(x, vx, vxx);
  const auto lN = [&](const typename M::State& xi) { return Eigen::Matrix<double, 1, 1>(cost.terminal(xi)); };
  const typename M::State g = central_difference<Eigen::Matrix<double, 1, M::nx>>(x, eps, lN).transpose();
  return rel_error(vx, g);
}

}  // namespace slung::solver::numdiff
