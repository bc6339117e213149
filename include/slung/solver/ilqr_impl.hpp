#pragma once
// Definitions of slung::solver::Ilqr (declared in slung/solver/ilqr.hpp). Include this in the one
// translation unit that instantiates Ilqr<Model> for a model (`template class Ilqr<Model>;`).
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "slung/solver/ilqr.hpp"

namespace slung::solver {

// Read once: the solve loop (also the MPC step) must not scan the environment every iteration.
inline bool debug_ilqr() {
  static const bool on = std::getenv("SLUNG_DEBUG_ILQR") != nullptr;
  return on;
}

template <DynamicsModel M>
Ilqr<M>::Ilqr(const M& model, int max_horizon)
    : x_(max_horizon + 1), u_(max_horizon), K_(max_horizon), d_(max_horizon), model_(model),
      xn_(max_horizon + 1), un_(max_horizon), A_(max_horizon), B_(max_horizon) {
  for (auto& u : u_) u = model.hover_input();
  for (auto& k : K_) k.setZero();
  for (auto& d : d_) d.setZero();
}

template <DynamicsModel M>
double Ilqr<M>::rollout(const State& x0, int N, double dt, const Cost& cost) {
  x_[0] = x0;
  double J = 0.0;
  for (int k = 0; k < N; ++k) {
    J += cost.stage(k, x_[k], u_[k]);
    if (!cost.known_step(k, x_[k], u_[k], x_[k + 1])) model_.step(x_[k], u_[k], dt, x_[k + 1]);
  }
  return J + cost.terminal(x_[N]);
}

// The Riccati products are done on matrices padded from nx to a multiple of 4 (zeros in the extra
// rows and columns, which stay zero): Eigen vectorizes a fixed-size 14-row product 2 doubles wide
// only, a 16-row one 4 (AVX) or 8 (AVX-512) wide.
template <int Nx>
constexpr int padded_size() {
#if defined(EIGEN_VECTORIZE_AVX)
  return (Nx + 3) / 4 * 4;
#else
  return Nx;
#endif
}

template <DynamicsModel M>
bool Ilqr<M>::backward_pass(int N, const Cost& cost, double reg, double& dv1, double& dv2) {
  constexpr int kNx = M::nx, kNu = M::nu, kPad = padded_size<M::nx>();
  using PadMatrix = Eigen::Matrix<double, kPad, kPad>;
  using PadInput = Eigen::Matrix<double, kPad, kNu>;
  using PadVector = Eigen::Matrix<double, kPad, 1>;
  using InputSquare = Eigen::Matrix<double, kNu, kNu>;
  State vx0;
  StateMatrix vxx0;
  cost.terminal_expansion(x_[N], vx0, vxx0);
  dv1 = dv2 = 0.0;
  // Value function and Jacobians in padded form.
  PadVector vx = PadVector::Zero();
  PadMatrix vxx = PadMatrix::Zero(), A = PadMatrix::Zero(), At, VA, AVA;
  PadInput B = PadInput::Zero(), VB, AVB, Kt = PadInput::Zero(), Mt = PadInput::Zero(), quxt = PadInput::Zero();
  vx.template head<kNx>() = vx0;
  vxx.template topLeftCorner<kNx, kNx>() = vxx0;
  State qx;
  Input qu;
  StateMatrix qxx;
  InputSquare quu;
  InputStateMatrix qux;
  for (int k = N - 1; k >= 0; --k) {
    cost.stage_expansion(k, x_[k], u_[k], e_);
    A.template topLeftCorner<kNx, kNx>() = A_[k];
    B.template topRows<kNx>() = B_[k];
    At = A.transpose();
    // Q_x = l_x + A' V_x, Q_u = l_u + B' V_x.
    qx = e_.lx;
    qx.noalias() += (At * vx).template head<kNx>();
    qu = e_.lu;
    qu.noalias() += B.transpose() * vx;
    // Q_xx = l_xx + A' V A, Q_uu = l_uu + B' V B, Q_ux = l_ux + B' V A = l_ux + (A' V B)'.
    VA.noalias() = vxx.lazyProduct(A);
    VB.noalias() = vxx.lazyProduct(B);
    AVA.noalias() = At.lazyProduct(VA);
    AVB.noalias() = At.lazyProduct(VB);
    qxx = e_.lxx + AVA.template topLeftCorner<kNx, kNx>();
    quu = e_.luu;
    quu.noalias() += B.transpose().lazyProduct(VB);
    qux = e_.lux + AVB.template topRows<kNx>().transpose();
    InputSquare quu_reg = quu;
    quu_reg.diagonal().array() += reg;
    // Positive definiteness by Cholesky; the solves use the explicit 3 x 3 inverse (cofactors):
    // Eigen's LLT::solve on a 3 x 14 right-hand side goes through its blocked triangular solver.
    const Eigen::LLT<InputSquare> llt(quu_reg);
    if (llt.info() != Eigen::Success) return false;
    const InputSquare quu_inv = quu_reg.inverse();
    d_[k].noalias() = -(quu_inv * qu);
    K_[k].noalias() = -quu_inv.lazyProduct(qux);
    const Input& d = d_[k];
    const InputStateMatrix& K = K_[k];
    const Input quud = quu * d;
    dv1 += d.dot(qu);
    dv2 += 0.5 * d.dot(quud);
    // V_x = Q_x + K'(Q_uu d + Q_u) + Q_ux' d,  V_xx = Q_xx + K'(Q_uu K + Q_ux) + Q_ux' K.
    vx.template head<kNx>() = qx;
    vx.template head<kNx>().noalias() += K.transpose() * (quud + qu);
    vx.template head<kNx>().noalias() += qux.transpose() * d;
    InputStateMatrix Mk = qux;
    Mk.noalias() += quu.lazyProduct(K);
    Kt.template topRows<kNx>() = K.transpose();
    Mt.template topRows<kNx>() = Mk.transpose();
    quxt.template topRows<kNx>() = qux.transpose();
    vxx.template topLeftCorner<kNx, kNx>() = qxx;
    vxx.noalias() += Kt.lazyProduct(Mt.transpose());
    vxx.noalias() += quxt.lazyProduct(Kt.transpose());
    vxx = 0.5 * (vxx + vxx.transpose()).eval();
  }
  return true;
}

template <DynamicsModel M>
IlqrInfo Ilqr<M>::solve(const State& x0, int N, double dt, const Cost& cost, const IlqrOptions& opt) {
  IlqrInfo info;
  double J = rollout(x0, N, dt, cost);
  if (!std::isfinite(J)) {
    info.numerical_error = true;
    info.cost = J;
    return info;
  }
  double reg = opt.reg_init;
  for (int it = 0; it < opt.max_iter; ++it) {
    if (std::chrono::steady_clock::now() > opt.deadline) {
      info.hit_deadline = true;
      break;
    }
    // Linearize along the current trajectory (the states are recomputed to get the Jacobians).
    State tmp;
    for (int k = 0; k < N; ++k) model_.step_jacobians(x_[k], u_[k], dt, tmp, A_[k], B_[k]);
    double dv1 = 0, dv2 = 0;
    bool ok = false;
    while (!ok) {
      ok = backward_pass(N, cost, reg, dv1, dv2);
      if (!ok) {
        reg = std::max(reg * 10.0, 1e-6);
        if (reg > opt.reg_max) {
          info.numerical_error = true;
          info.cost = J;
          return info;
        }
      }
    }
    ++info.iterations;
    // Stationary already: the Newton model predicts no decrease worth a line search (e.g. a goal
    // equal to the start, where J = 0 and no step can decrease it).
    if (-(dv1 + dv2) <= opt.abs_tol) {
      info.converged = true;
      break;
    }
    // Line search (seed Algorithm 2 schedule) with a sufficient-decrease test.
    bool accepted = false;
    double accepted_alpha = 0.0;
    double Jnew = J;
    for (int ls = 0; ls < opt.max_line_search; ++ls) {
      const double alpha =
          opt.max_line_search > 1 ? std::pow(10.0, -opt.k_line * ls / (opt.max_line_search - 1)) : 1.0;
      xn_[0] = x0;
      double Jt = 0.0;
      bool pruned = false;
      for (int k = 0; k < N; ++k) {
        un_[k] = u_[k] + alpha * d_[k];
        un_[k].noalias() += K_[k] * (xn_[k] - x_[k]);
        Jt += cost.stage(k, xn_[k], un_[k]);
        // Cannot end below J whatever the remaining stages cost (margin for the rounding of the sum).
        const double lb = cost.suffix_lower_bound(k + 1);
        if (Jt + lb >= J + 1e-9 * (std::abs(J) + std::abs(lb))) {
          pruned = true;
          break;
        }
        if (!cost.known_step(k, xn_[k], un_[k], xn_[k + 1])) model_.step(xn_[k], un_[k], dt, xn_[k + 1]);
      }
      if (pruned) continue;
      Jt += cost.terminal(xn_[N]);
      const double expected = -(alpha * dv1 + alpha * alpha * dv2);
      if (std::isfinite(Jt) && Jt < J && (J - Jt) >= 1e-4 * expected) {
        if (debug_ilqr())
          std::fprintf(stderr, "    it %d alpha %.3g reg %.2g J %.6g -> %.6g expected %.3g\n", it, alpha, reg, J, Jt,
                       expected);
        Jnew = Jt;
        accepted_alpha = alpha;
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      reg = std::max(reg * 10.0, 1e-4);
      if (reg > opt.reg_max) {
        // No step accepted even at the largest damping. A minimum if the least-damped Newton model
        // predicts less decrease than the convergence tolerance (stationarity test); a stall otherwise.
        double r = opt.reg_init, e1 = 0.0, e2 = 0.0;
        while (!backward_pass(N, cost, r, e1, e2) && r <= opt.reg_max) r = std::max(r * 10.0, 1e-6);
        const double predicted = -(e1 + e2);
        if (r <= opt.reg_max && predicted <= opt.rel_tol * std::abs(J) + opt.abs_tol) info.converged = true;
        else info.stalled = true;
        break;
      }
      continue;
    }
    // Levenberg-Marquardt-like schedule: a short accepted step means the local quadratic model was
    // too optimistic, so the next step is damped more; a full step relaxes the damping.
    if (accepted_alpha < 0.5) reg = std::max(reg * 4.0, 1e-3);
    else reg = std::max(opt.reg_init, reg * 0.3);
    for (int k = 0; k < N; ++k) {
      u_[k] = un_[k];
      x_[k] = xn_[k];
    }
    x_[N] = xn_[N];
    const double dec = J - Jnew;
    J = Jnew;
    // Converged when the decrease is below the tolerance, unless it was a short step of a model
    // that predicted much more for the full step (the quadratic model is poor there: iterate on,
    // damped, instead of calling a slow start a minimum).
    const double tol = opt.rel_tol * std::abs(J) + opt.abs_tol;
    if (dec < tol && (opt.short_step_factor <= 0.0 || accepted_alpha >= 0.5 || -(dv1 + dv2) < opt.short_step_factor * tol)) {
      info.converged = true;
      break;
    }
  }
  info.cost = J;
  return info;
}

}  // namespace slung::solver
