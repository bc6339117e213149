#include "slung/plan/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::plan {

using model::Idx;

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
}  // namespace

// Augmented Lagrangian (2.24) for constraints c >= 0 in the Powell-Hestenes-Rockafellar form
//   phi(c) = (max(0, lambda - mu c)^2 - lambda^2) / (2 mu),
// whose multiplier update lambda <- max(0, lambda - mu c) is (2.26) with the sign kept >= 0.
class Planner::AlCost final : public TrajectoryCost {
 public:
  AlCost(const SafetyModel& safety, const PlannerSettings& s, int N)
      : safety_(safety), N_(N), ns_(safety.num_state()), nu_(SafetyModel::num_input()), dt_(s.dt) {
    for (int i = 0; i < model::kNx; ++i) {
      Q_(i) = s.q_diag[i];
      L_(i) = s.l_diag[i];
    }
    for (int i = 0; i < model::kNu; ++i) R_(i) = s.r_diag[i];
    const std::size_t n = static_cast<std::size_t>((N + 1) * (ns_ + nu_));
    lambda_.assign(n, 0.0);
    mu_.assign(n, s.penalty_init);
    c_buf_.resize(std::max(ns_, nu_));
    gx_buf_.resize(ns_);
  }

  void set_goal(const State& xf, const Input& ud) { xf_ = xf; ud_ = ud; }

  double* lambda_state(int k) { return &lambda_[static_cast<std::size_t>(k * (ns_ + nu_))]; }
  double* mu_state(int k) { return &mu_[static_cast<std::size_t>(k * (ns_ + nu_))]; }
  double* lambda_input(int k) { return lambda_state(k) + ns_; }
  double* mu_input(int k) { return mu_state(k) + ns_; }
  const double* lambda_state(int k) const { return &lambda_[static_cast<std::size_t>(k * (ns_ + nu_))]; }
  const double* mu_state(int k) const { return &mu_[static_cast<std::size_t>(k * (ns_ + nu_))]; }
  int stride() const { return ns_ + nu_; }
  std::vector<double>& lambda() { return lambda_; }
  std::vector<double>& mu() { return mu_; }

  static double phi(double c, double lam, double mu) {
    const double a = std::max(0.0, lam - mu * c);
    return (a * a - lam * lam) / (2.0 * mu);
  }

  double quad_stage(const State& x, const Input& u) const {
    const State dx = x - xf_;
    const Input du = u - ud_;
    return 0.5 * dt_ * (dx.dot(Q_.cwiseProduct(dx)) + du.dot(R_.cwiseProduct(du)));
  }
  double quad_terminal(const State& x) const {
    const State dx = x - xf_;
    return 0.5 * dx.dot(L_.cwiseProduct(dx));
  }

  double al_state(int k, const State& x) const {
    safety_.state_constraints(x, c_buf_.data(), nullptr);
    const double* lam = lambda_state(k);
    const double* mu = mu_state(k);
    double s = 0.0;
    for (int j = 0; j < ns_; ++j) s += phi(c_buf_[j], lam[j], mu[j]);
    return s;
  }
  double al_input(int k, const Input& u) const {
    safety_.input_constraints(u, c_buf_.data(), nullptr);
    const double* lam = lambda_state(k) + ns_;
    const double* mu = mu_state(k) + ns_;
    double s = 0.0;
    for (int j = 0; j < nu_; ++j) s += phi(c_buf_[j], lam[j], mu[j]);
    return s;
  }

  double stage(int k, const State& x, const Input& u) const override {
    // The state at k = 0 is fixed, so its constraints cannot be influenced: skipped.
    return quad_stage(x, u) + (k > 0 ? al_state(k, x) : 0.0) + al_input(k, u);
  }
  double terminal(const State& x) const override { return quad_terminal(x) + al_state(N_, x); }

  void add_state_terms(int k, const State& x, State& lx, StateMatrix& lxx) const {
    safety_.state_constraints(x, c_buf_.data(), gx_buf_.data());
    const double* lam = lambda_state(k);
    const double* mu = mu_state(k);
    for (int j = 0; j < ns_; ++j) {
      const double a = lam[j] - mu[j] * c_buf_[j];
      if (a <= 0.0) continue;
      lx.noalias() -= a * gx_buf_[j];
      lxx.noalias() += mu[j] * gx_buf_[j] * gx_buf_[j].transpose();
    }
  }

  void stage_expansion(int k, const State& x, const Input& u, StageExpansion& e) const override {
    const State dx = x - xf_;
    e.lx = dt_ * Q_.cwiseProduct(dx);
    e.lxx = (dt_ * Q_).asDiagonal();
    e.lu = dt_ * R_.cwiseProduct(u - ud_);
    e.luu = (dt_ * R_).asDiagonal();
    e.lux.setZero();
    if (k > 0) add_state_terms(k, x, e.lx, e.lxx);
    Input gu[3];
    double cu[3];
    safety_.input_constraints(u, cu, gu);
    const double* lam = lambda_state(k) + ns_;
    const double* mu = mu_state(k) + ns_;
    for (int j = 0; j < nu_; ++j) {
      const double a = lam[j] - mu[j] * cu[j];
      if (a <= 0.0) continue;
      e.lu.noalias() -= a * gu[j];
      e.luu.noalias() += mu[j] * gu[j] * gu[j].transpose();
    }
  }

  void terminal_expansion(const State& x, State& vx, StateMatrix& vxx) const override {
    vx = L_.cwiseProduct(x - xf_);
    vxx = L_.asDiagonal();
    add_state_terms(N_, x, vx, vxx);
  }

  // Multiplier and penalty update (Algorithm 1, lines 5-12); returns the max violation.
  double update(const std::vector<State>& x, const std::vector<Input>& u, double tol, double scale,
                double mu_max) {
    double viol = 0.0;
    for (int k = 0; k <= N_; ++k) {
      if (k > 0) {
        safety_.state_constraints(x[k], c_buf_.data(), nullptr);
        double* lam = lambda_state(k);
        double* mu = mu_state(k);
        for (int j = 0; j < ns_; ++j) {
          viol = std::max(viol, -c_buf_[j]);
          lam[j] = std::max(0.0, lam[j] - mu[j] * c_buf_[j]);
          if (c_buf_[j] < -tol) mu[j] = std::min(mu[j] * scale, mu_max);
        }
      }
      if (k < N_) {
        safety_.input_constraints(u[k], c_buf_.data(), nullptr);
        double* lam = lambda_input(k);
        double* mu = mu_input(k);
        for (int j = 0; j < nu_; ++j) {
          viol = std::max(viol, -c_buf_[j]);
          lam[j] = std::max(0.0, lam[j] - mu[j] * c_buf_[j]);
          if (c_buf_[j] < -tol) mu[j] = std::min(mu[j] * scale, mu_max);
        }
      }
    }
    return viol;
  }

  double violation(const std::vector<State>& x, const std::vector<Input>& u) const {
    double viol = 0.0;
    for (int k = 1; k <= N_; ++k) {
      safety_.state_constraints(x[k], c_buf_.data(), nullptr);
      for (int j = 0; j < ns_; ++j) viol = std::max(viol, -c_buf_[j]);
    }
    for (int k = 0; k < N_; ++k) {
      safety_.input_constraints(u[k], c_buf_.data(), nullptr);
      for (int j = 0; j < nu_; ++j) viol = std::max(viol, -c_buf_[j]);
    }
    return viol;
  }

  double tracking(const std::vector<State>& x, const std::vector<Input>& u) const {
    double J = 0.0;
    for (int k = 0; k < N_; ++k) J += quad_stage(x[k], u[k]);
    return J + quad_terminal(x[N_]);
  }

 private:
  const SafetyModel& safety_;
  int N_, ns_, nu_;
  double dt_;
  State Q_, L_, xf_ = State::Zero();
  Input R_, ud_ = Input::Zero();
  std::vector<double> lambda_, mu_;
  mutable std::vector<double> c_buf_;
  mutable std::vector<State> gx_buf_;
};

namespace {
PlannerSettings checked(const PlannerSettings& s) {
  if (s.horizon < 2) throw InvalidInput("planner.horizon", fmt::format("must be >= 2, got {}", s.horizon));
  if (!(s.dt > 0.0)) throw InvalidInput("planner.dt", fmt::format("must be > 0, got {}", s.dt));
  return s;
}
}  // namespace

Planner::Planner(const Scenario& sc)
    : settings_(checked(sc.planner)),
      model_(model::FirstOrderParams::from(sc)),
      safety_(sc, settings_),
      cost_(std::make_unique<AlCost>(safety_, settings_, settings_.horizon)),
      ilqr_(model_, settings_.horizon) {}

Planner::~Planner() = default;

double Planner::tracking_cost(const std::vector<State>& x, const std::vector<Input>& u, const State& xf) const {
  AlCost c(safety_, settings_, settings_.horizon);
  c.set_goal(xf, model_.hover_input());
  return c.tracking(x, u);
}

double Planner::max_violation(const std::vector<State>& x, const std::vector<Input>& u) const {
  return cost_->violation(x, u);
}

Plan Planner::plan(const State& x0, const Vec3& goal_load, double t0, const Plan* warm) {
  const auto start = Clock::now();
  const int N = settings_.horizon;
  const double dt = settings_.dt;
  const State xf = model_.rest_state(goal_load);
  cost_->set_goal(xf, model_.hover_input());

  // Initial guess: the previous plan shifted in time (inputs and multipliers), else hover.
  auto& lam = cost_->lambda();
  auto& mu = cost_->mu();
  const int stride = cost_->stride();
  if (warm && warm->valid() && static_cast<int>(warm->u.size()) == N) {
    const int shift = std::max(0, static_cast<int>(std::lround((t0 - warm->t0) / dt)));
    for (int k = 0; k < N; ++k) ilqr_.u_[k] = warm->u[std::min(k + shift, N - 1)];
    if (shift > 0) {
      for (int k = 0; k <= N; ++k) {
        const int src = std::min(k + shift, N);
        for (int j = 0; j < stride; ++j) {
          lam[k * stride + j] = lam[src * stride + j];
          mu[k * stride + j] = std::max(settings_.penalty_init, 0.1 * mu[src * stride + j]);
        }
      }
    }
  } else {
    for (int k = 0; k < N; ++k) ilqr_.u_[k] = model_.hover_input();
    std::fill(lam.begin(), lam.end(), 0.0);
    std::fill(mu.begin(), mu.end(), settings_.penalty_init);
  }

  IlqrOptions opt;
  opt.rel_tol = settings_.inner_tol;
  opt.deadline = start + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(settings_.time_budget_s));
  Plan out;
  out.dt = dt;
  out.t0 = t0;
  PlanInfo& info = out.info;
  double viol = 0.0;
  bool inner_converged = false;
  int total = 0;
  for (int outer = 0; outer < settings_.max_outer_iter; ++outer) {
    opt.max_iter = std::min(settings_.max_inner_iter, settings_.max_total_iter - total);
    if (opt.max_iter <= 0) break;
    const IlqrInfo ii = ilqr_.solve(x0, N, dt, *cost_, opt);
    total += ii.iterations;
    info.outer_iterations = outer + 1;
    if (ii.numerical_error) {
      info.status = Status::NumericalError;
      info.message = "iLQR produced a non-finite cost or could not regularize the backward pass";
      break;
    }
    inner_converged = ii.converged;
    viol = cost_->violation(ilqr_.x_, ilqr_.u_);
    if (viol <= settings_.constraint_tol && inner_converged) break;
    if (ii.hit_deadline) break;
    cost_->update(ilqr_.x_, ilqr_.u_, settings_.constraint_tol, settings_.penalty_scale, settings_.penalty_max);
  }
  info.iterations = total;
  out.x.assign(ilqr_.x_.begin(), ilqr_.x_.begin() + N + 1);
  out.u.assign(ilqr_.u_.begin(), ilqr_.u_.begin() + N);
  viol = cost_->violation(out.x, out.u);
  info.max_violation = viol;
  info.cost = cost_->tracking(out.x, out.u);
  bool finite = true;
  for (const auto& x : out.x) finite = finite && x.allFinite();
  if (!finite) info.status = Status::NumericalError;
  if (info.status != Status::NumericalError) {
    const bool feasible = viol <= settings_.constraint_tol;
    const bool timed_out = Clock::now() > opt.deadline;
    if (feasible && inner_converged) {
      info.status = Status::Solved;
      info.message = "converged; all constraints satisfied";
    } else if (timed_out) {
      info.status = Status::TimeLimit;
      info.message = fmt::format("time budget {:.0f} ms exhausted; max violation {:.3g}{}",
                                 1e3 * settings_.time_budget_s, viol, feasible ? " (feasible)" : "");
    } else if (feasible) {
      info.status = Status::MaxIterations;
      info.message = fmt::format("iteration budget exhausted with a feasible trajectory (violation {:.3g})", viol);
    } else {
      info.status = info.outer_iterations >= settings_.max_outer_iter ? Status::Infeasible : Status::MaxIterations;
      info.message = fmt::format("constraints violated by {:.3g} after {} outer / {} inner iterations", viol,
                                 info.outer_iterations, total);
    }
  } else if (info.message.empty()) {
    info.message = "non-finite state in the planned trajectory";
  }
  info.solve_ms = ms_since(start);
  return out;
}

}  // namespace slung::plan
