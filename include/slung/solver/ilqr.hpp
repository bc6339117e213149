#pragma once
// iLQR / SLQ core shared by the AL-iLQR planner (seed Algorithm 1, inner loop) and the SLQ MPC
// (seed Algorithm 2), written once for any DynamicsModel (slung/solver/model.hpp): forward
// rollout, Gauss-Newton quadratization supplied by a TrajectoryCost, regularized backward Riccati
// pass, and a line search on the step length. All buffers are allocated in the constructor;
// solve() allocates nothing. The definitions are in slung/solver/ilqr_impl.hpp: a module that
// uses a model instantiates Ilqr<Model> once there (plan does it for the first-order model).
#include <chrono>
#include <limits>
#include <vector>

#include "slung/solver/model.hpp"

namespace slung::solver {

/// Quadratic expansion of one stage cost l(x, u) (Gauss-Newton: second-order terms of the
/// constraint functions are dropped, their outer products kept).
template <DynamicsModel M>
struct StageExpansion {
  typename M::State lx;
  typename M::Input lu;
  typename M::StateMatrix lxx;
  Eigen::Matrix<double, M::nu, M::nu> luu;
  Eigen::Matrix<double, M::nu, M::nx> lux;
};

/// A cost over a horizon of N inputs: sum_k l_k(x_k, u_k) + l_N(x_N).
template <DynamicsModel M>
class TrajectoryCost {
 public:
  using State = typename M::State;
  using Input = typename M::Input;
  using StateMatrix = typename M::StateMatrix;
  virtual ~TrajectoryCost() = default;
  virtual double stage(int k, const State& x, const Input& u) const = 0;
  virtual double terminal(const State& x) const = 0;
  virtual void stage_expansion(int k, const State& x, const Input& u, StageExpansion<M>& e) const = 0;
  virtual void terminal_expansion(const State& x, State& vx, StateMatrix& vxx) const = 0;
  /// A lower bound of sum_{i >= k} l_i + l_N over every trajectory (k = N: of l_N alone). The line
  /// search stops a trial rollout as soon as its partial cost plus this bound cannot beat the
  /// current cost (the same trials are rejected, only earlier). Default: no bound.
  virtual double suffix_lower_bound(int k) const { return -std::numeric_limits<double>::infinity(); }
  /// The model's step from (x, u) if the cost has already computed it for stage k (bitwise the
  /// same as M::step), to save the rollout that work. Default: never.
  virtual bool known_step(int k, const State& x, const Input& u, State& next) const { return false; }
};

struct IlqrOptions {
  int max_iter = 50;
  double rel_tol = 1e-4;           // stop when the relative cost decrease is below this
  double abs_tol = 1e-7;
  int max_line_search = 8;
  double k_line = 3.0;             // alpha_i = 10^(-k_line (i-1)/(max_line-1)), seed Algorithm 2
  double reg_init = 1e-6;
  double reg_max = 1e8;
  // A decrease below the tolerance after a step shorter than 0.5 counts as convergence only if
  // the full step's predicted decrease is below this times the tolerance (<= 0: always).
  double short_step_factor = 0.0;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

struct IlqrInfo {
  int iterations = 0;
  double cost = 0.0;
  bool converged = false;          // relative decrease below rel_tol, or a stall at a stationary point
  bool stalled = false;            // no step accepted at reg_max and the Newton model still predicted
                                   // a decrease above the tolerance: not a verified minimum
  bool numerical_error = false;
  bool hit_deadline = false;
};

template <DynamicsModel M>
class Ilqr {
 public:
  using State = typename M::State;
  using Input = typename M::Input;
  using StateMatrix = typename M::StateMatrix;
  using InputMatrix = typename M::InputMatrix;
  using InputStateMatrix = Eigen::Matrix<double, M::nu, M::nx>;
  using Cost = TrajectoryCost<M>;

  /// `model` must outlive the solver.
  Ilqr(const M& model, int max_horizon);

  /// Optimizes u_[0..N) in place from x0 (u_ is the initial guess). States in x_[0..N].
  IlqrInfo solve(const State& x0, int N, double dt, const Cost& cost, const IlqrOptions& opt);

  /// Rolls out u_ from x0 into x_ and returns the cost.
  double rollout(const State& x0, int N, double dt, const Cost& cost);

  int max_horizon() const { return static_cast<int>(u_.size()); }
  std::vector<State> x_;           // N+1 states
  std::vector<Input> u_;           // N inputs
  std::vector<InputStateMatrix> K_;  // feedback gains of the last backward pass
  std::vector<Input> d_;           // feedforward steps of the last backward pass

 private:
  bool backward_pass(int N, const Cost& cost, double reg, double& dv1, double& dv2);

  const M& model_;
  std::vector<State> xn_;
  std::vector<Input> un_;
  std::vector<StateMatrix> A_;
  std::vector<InputMatrix> B_;
  StageExpansion<M> e_;
};

}  // namespace slung::solver
