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

struct StepErrors {
  double dx = 0.0;  // of dF/dx
  double du = 0.0;  // of dF/du
  double next = 0.0;  // step_jacobians' next state vs step's (rounding only)
};

/// step_jacobians(x, u, h) against central differences of step() with increment eps.
template <DynamicsModel M>
StepErrors check_step(const M& m, const typename M::State& x, const typename M::Input& u, double h,
                      double eps = 1e-6) {
  typename M::State next, nj, xp, xm;
  typename M::StateMatrix A, An;
  typename M::InputMatrix B, Bn;
  m.step(x, u, h, next);
  m.step_jacobians(x, u, h, nj, A, B);
  for (int i = 0; i < M::nx; ++i) {
    typename M::State a = x, b = x;
    a[i] += eps;
    b[i] -= eps;
    m.step(a, u, h, xp);
    m.step(b, u, h, xm);
    An.col(i) = (xp - xm) / (2 * eps);
  }
  for (int i = 0; i < M::nu; ++i) {
    typename M::Input a = u, b = u;
    a[i] += eps;
    b[i] -= eps;
    m.step(x, a, h, xp);
    m.step(x, b, h, xm);
    Bn.col(i) = (xp - xm) / (2 * eps);
  }
  return {rel_error(A, An), rel_error(B, Bn), (next - nj).cwiseAbs().maxCoeff()};
}

/// For a model with dense output (step_dense / step_dense_jacobians, solver/rk4.hpp): the
/// Jacobians of the state at fraction theta of the step against central differences of
/// step_dense(). Returns the larger of the two relative errors (x, u).
template <DynamicsModel M>
double check_dense(const M& m, const typename M::State& x, const typename M::Input& u, double h, double theta,
                   double eps = 1e-6) {
  typename M::State next, out, op, om;
  typename M::StateMatrix Ad, Aj, An;
  typename M::InputMatrix Bd, Bj, Bn;
  m.step_dense_jacobians(x, u, h, 1, &theta, next, Ad, Bd, &out, &Aj, &Bj);
  for (int i = 0; i < M::nx; ++i) {
    typename M::State a = x, b = x;
    a[i] += eps;
    b[i] -= eps;
    m.step_dense(a, u, h, 1, &theta, next, &op);
    m.step_dense(b, u, h, 1, &theta, next, &om);
    An.col(i) = (op - om) / (2 * eps);
  }
  for (int i = 0; i < M::nu; ++i) {
    typename M::Input a = u, b = u;
    a[i] += eps;
    b[i] -= eps;
    m.step_dense(x, a, h, 1, &theta, next, &op);
    m.step_dense(x, b, h, 1, &theta, next, &om);
    Bn.col(i) = (op - om) / (2 * eps);
  }
  return std::max(rel_error(Aj, An), rel_error(Bj, Bn));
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
  typename M::State gx;
  typename M::Input gu;
  for (int i = 0; i < M::nx; ++i) {
    typename M::State a = x, b = x;
    a[i] += eps;
    b[i] -= eps;
    gx[i] = (cost.stage(k, a, u) - cost.stage(k, b, u)) / (2 * eps);
  }
  for (int i = 0; i < M::nu; ++i) {
    typename M::Input a = u, b = u;
    a[i] += eps;
    b[i] -= eps;
    gu[i] = (cost.stage(k, x, a) - cost.stage(k, x, b)) / (2 * eps);
  }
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
  typename M::State vx, g;
  typename M::StateMatrix vxx;
  cost.terminal_expansion(x, vx, vxx);
  for (int i = 0; i < M::nx; ++i) {
    typename M::State a = x, b = x;
    a[i] += eps;
    b[i] -= eps;
    g[i] = (cost.terminal(a) - cost.terminal(b)) / (2 * eps);
  }
  return rel_error(vx, g);
}

}  // namespace slung::solver::numdiff
