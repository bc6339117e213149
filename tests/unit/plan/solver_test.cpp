// What the planner hands to iLQR, checked against its own values (finite differences), and iLQR on
// its own against a problem with a known solution (docs/planner.md).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/ilqr.hpp"
#include "slung/plan/planner.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::plan;
using model::Idx;

namespace {

using slung::test_support::example;

using StageHessian = Eigen::Matrix<double, model::kNx + model::kNu, model::kNx + model::kNu>;

StageHessian joint(const StageExpansion& e) {
  StageHessian H;
  H.topLeftCorner<model::kNx, model::kNx>() = e.lxx;
  H.topRightCorner<model::kNx, model::kNu>() = e.lux.transpose();
  H.bottomLeftCorner<model::kNu, model::kNx>() = e.lux;
  H.bottomRightCorner<model::kNu, model::kNu>() = e.luu;
  return H;
}

}  // namespace

// The gradient of the augmented-Lagrangian stage cost (quadratic and Huber tracking terms, node,
// inter-node and input constraint terms, chained through the inter-node states) against central
// differences of the stage cost itself, at random states and inputs around the gap example's
// plan, with the multipliers and penalties an interrupted solve leaves (many active); the
// Gauss-Newton Hessian is symmetric positive semi-definite.
TEST(AlCost, StageGradientMatchesFiniteDifferencesAndHessianIsPsd) {
  for (const char* name : {"gap", "zigzag"}) {
    Scenario sc = example(name);
    sc.planner.max_outer_iter = 4;  // stop early: multipliers and penalties in mid-solve
    Planner planner(sc);
    planner.set_time_budget(0.0);
    const Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
    const TrajectoryCost& cost = planner.trajectory_cost();
    slung::Random rng(11);
    int checked = 0;
    for (int trial = 0; trial < 40; ++trial) {
      const int k = 1 + static_cast<int>(rng.integer(0, static_cast<std::int64_t>(p.u.size()) - 2));
      State x = p.x[static_cast<std::size_t>(k)];
      Input u = p.u[static_cast<std::size_t>(k)];
      for (int i = 0; i < model::kNx; ++i) x(i) += rng.uniform(-0.02, 0.02);
      for (int i = 0; i < model::kNu; ++i) u(i) += rng.uniform(-0.02, 0.02) * (i == 0 ? 10.0 : 1.0);
      StageExpansion e;
      cost.stage_expansion(k, x, u, e);
      const double h = 1e-6;
      for (int i = 0; i < model::kNx; ++i) {
        State xp = x, xm = x;
        xp(i) += h;
        xm(i) -= h;
        const double fd = (cost.stage(k, xp, u) - cost.stage(k, xm, u)) / (2 * h);
        EXPECT_NEAR(e.lx(i), fd, 1e-4 * (1.0 + std::abs(fd))) << name << " stage " << k << " x" << i;
      }
      for (int i = 0; i < model::kNu; ++i) {
        Input up = u, um = u;
        up(i) += h;
        um(i) -= h;
        const double fd = (cost.stage(k, x, up) - cost.stage(k, x, um)) / (2 * h);
        EXPECT_NEAR(e.lu(i), fd, 1e-4 * (1.0 + std::abs(fd))) << name << " stage " << k << " u" << i;
      }
      const StageHessian H = joint(e);
      EXPECT_LT((H - H.transpose()).norm(), 1e-9 * (1.0 + H.norm()));
      const double lo = Eigen::SelfAdjointEigenSolver<StageHessian>(H).eigenvalues().minCoeff();
      EXPECT_GE(lo, -1e-9 * (1.0 + H.norm())) << name << " stage " << k;
      ++checked;
    }
    EXPECT_EQ(checked, 40);
    // The terminal expansion likewise.
    const State xN = p.x.back();
    State vx;
    model::StateMatrix vxx;
    cost.terminal_expansion(xN, vx, vxx);
    for (int i = 0; i < model::kNx; ++i) {
      State xp = xN, xm = xN;
      xp(i) += 1e-6;
      xm(i) -= 1e-6;
      const double fd = (cost.terminal(xp) - cost.terminal(xm)) / 2e-6;
      EXPECT_NEAR(vx(i), fd, 1e-4 * (1.0 + std::abs(fd))) << name << " terminal x" << i;
    }
  }
}

// Where no constraint term is active or near-active and the goal is within the Huber radius, the
// Gauss-Newton Hessian is the exact one: it matches finite differences of the gradient.
TEST(AlCost, HessianIsExactWithoutActiveConstraints) {
  const Scenario sc = example("free");
  Planner planner(sc);
  planner.set_time_budget(0.0);
  planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  const TrajectoryCost& cost = planner.trajectory_cost();
  State x = planner.model().rest_state(sc.goal_load + Vec3(0.5, -0.3, 0.2));
  x.segment<3>(Idx::vL) = Vec3(0.2, 0.1, 0.0);
  const Input u = planner.model().hover_input() + Input(0.5, 0.02, -0.01);
  StageExpansion e, ep, em;
  cost.stage_expansion(5, x, u, e);
  for (int i = 0; i < model::kNx; ++i) {
    State xp = x, xm = x;
    xp(i) += 1e-5;
    xm(i) -= 1e-5;
    cost.stage_expansion(5, xp, u, ep);
    cost.stage_expansion(5, xm, u, em);
    const State col = (ep.lx - em.lx) / 2e-5;
    EXPECT_LT((e.lxx.col(i) - col).norm(), 1e-5 * (1.0 + col.norm())) << "x" << i;
  }
}

// A Huber term beyond its radius: value, gradient and Hessian of the tracking cost against finite
// differences far from the goal (a 30 m move).
TEST(AlCost, HuberTermFarFromTheGoal) {
  Scenario sc = example("free");
  sc.goal_load = sc.start_load + Vec3(30, 5, 0);
  Planner planner(sc);
  planner.set_time_budget(0.0);
  sc.planner.max_outer_iter = 1;
  planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  const TrajectoryCost& cost = planner.trajectory_cost();
  State x = planner.model().rest_state(sc.start_load + Vec3(2, 1, 0));
  const Input u = planner.model().hover_input();
  StageExpansion e, ep, em;
  cost.stage_expansion(3, x, u, e);
  for (int i = 0; i < 3; ++i) {
    State xp = x, xm = x;
    xp(i) += 1e-5;
    xm(i) -= 1e-5;
    EXPECT_NEAR(e.lx(i), (cost.stage(3, xp, u) - cost.stage(3, xm, u)) / 2e-5, 1e-4 * (1 + std::abs(e.lx(i))));
    cost.stage_expansion(3, xp, u, ep);
    cost.stage_expansion(3, xm, u, em);
    const Eigen::Vector3d col = (ep.lx - em.lx).head<3>() / 2e-5;
    EXPECT_LT((e.lxx.block<3, 1>(0, i) - col).norm(), 1e-5 * (1.0 + col.norm())) << "x" << i;
  }
  // Linear growth: the gradient's weighted size is the Huber threshold, not the distance.
  const double pull = std::sqrt(e.lx.head<3>().dot(e.lx.head<3>().cwiseQuotient(
      Eigen::Vector3d(sc.planner.q_diag[0], sc.planner.q_diag[1], sc.planner.q_diag[2]))));
  const double thr = sc.planner.huber_radius * std::sqrt(sc.planner.q_diag[0]);
  EXPECT_NEAR(pull, sc.planner.dt * thr, 1e-9 * thr);
}

namespace {
// Quadratic tracking of hover at `goal` for the standalone iLQR test (no constraints).
class QuadraticCost final : public TrajectoryCost {
 public:
  QuadraticCost(const model::SlungFirstOrder& m, const Vec3& goal, double dt) : xf_(m.rest_state(goal)), uf_(m.hover_input()), dt_(dt) {
    Q_.setConstant(10.0);
    Q_.segment<3>(Idx::xL).setConstant(100.0);
    R_ = Input(1.0, 50.0, 50.0);
  }
  double stage(int, const State& x, const Input& u) const override {
    return 0.5 * dt_ * ((x - xf_).dot(Q_.cwiseProduct(x - xf_)) + (u - uf_).dot(R_.cwiseProduct(u - uf_)));
  }
  double terminal(const State& x) const override { return 0.5 * (x - xf_).dot((10.0 * Q_).cwiseProduct(x - xf_)); }
  void stage_expansion(int, const State& x, const Input& u, StageExpansion& e) const override {
    e.lx = dt_ * Q_.cwiseProduct(x - xf_);
    e.lu = dt_ * R_.cwiseProduct(u - uf_);
    e.lxx = (dt_ * Q_).asDiagonal();
    e.luu = (dt_ * R_).asDiagonal();
    e.lux.setZero();
  }
  void terminal_expansion(const State& x, State& vx, model::StateMatrix& vxx) const override {
    vx = (10.0 * Q_).cwiseProduct(x - xf_);
    vxx = (10.0 * Q_).asDiagonal();
  }

 private:
  State xf_, Q_;
  Input uf_, R_;
  double dt_;
};
}  // namespace

// iLQR alone on an unconstrained problem whose solution is characterised exactly: at the optimum
// the gradient of the total cost with respect to every input vanishes (first-order optimality),
// checked by finite differences of rollouts; and the solve reports convergence, not a stall.
TEST(Ilqr, ConvergesToAStationaryPointOfAKnownProblem) {
  const model::SlungFirstOrder m{model::FirstOrderParams{}};
  const int N = 40;
  const double dt = 0.05;
  Ilqr ilqr(m, N);
  const QuadraticCost cost(m, Vec3(1.0, -0.5, 1.3), dt);
  const State x0 = m.rest_state(Vec3(0, 0, 1));
  IlqrOptions opt;
  opt.max_iter = 100;
  opt.rel_tol = 1e-12;
  opt.abs_tol = 1e-12;
  const IlqrInfo info = ilqr.solve(x0, N, dt, cost, opt);
  EXPECT_TRUE(info.converged);
  EXPECT_FALSE(info.stalled);
  EXPECT_FALSE(info.numerical_error);
  const std::vector<Input> u_opt(ilqr.u_.begin(), ilqr.u_.begin() + N);
  const double J = ilqr.rollout(x0, N, dt, cost);
  EXPECT_NEAR(J, info.cost, 1e-9 * std::abs(J));
  double grad_max = 0.0;
  for (int k = 0; k < N; k += 3)
    for (int i = 0; i < model::kNu; ++i) {
      const double h = i == 0 ? 1e-4 : 1e-6;
      ilqr.u_[static_cast<std::size_t>(k)](i) = u_opt[static_cast<std::size_t>(k)](i) + h;
      const double jp = ilqr.rollout(x0, N, dt, cost);
      ilqr.u_[static_cast<std::size_t>(k)](i) = u_opt[static_cast<std::size_t>(k)](i) - h;
      const double jm = ilqr.rollout(x0, N, dt, cost);
      ilqr.u_[static_cast<std::size_t>(k)](i) = u_opt[static_cast<std::size_t>(k)](i);
      grad_max = std::max(grad_max, std::abs(jp - jm) / (2 * h));
    }
  // For scale: the gradient at the hover initial guess.
  std::fill(ilqr.u_.begin(), ilqr.u_.end(), m.hover_input());
  const double j0 = ilqr.rollout(x0, N, dt, cost);
  ilqr.u_[5](1) += 1e-6;
  const double g0 = std::abs(ilqr.rollout(x0, N, dt, cost) - j0) / 1e-6;
  EXPECT_GT(J, 0.0);
  EXPECT_LT(J, j0);
  EXPECT_LT(grad_max, 1e-4 * std::max(1.0, g0)) << "initial gradient " << g0;
}
