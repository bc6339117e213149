// The NumDiff checks (slung/solver/numdiff.hpp) on every model of the project and on every cost
// handed to the solver, and the one iLQR written against the DynamicsModel concept solving on
// each model.
#include <gtest/gtest.h>

#include <cmath>

#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/plan/planner.hpp"
#include "slung/solver/ilqr_impl.hpp"
#include "slung/solver/numdiff.hpp"
#include "slung/solver/rk4.hpp"
#include "support/test_support.hpp"

namespace slung {
namespace {

using slung::test_support::example;

model::SlungFirstOrder make_model(const Scenario& sc, model::SlungFirstOrder*) {
  return model::SlungFirstOrder(model::FirstOrderParams::from(sc));
}
model::SlungTimeDelay make_model(const Scenario& sc, model::SlungTimeDelay*) {
  return model::SlungTimeDelay(model::TimeDelayParams::from(sc));
}

// A random state of the model's manifold: |q| = l, w orthogonal to q, small extra states.
template <class M>
typename M::State random_state(const M& m, Random& rng, double l) {
  typename M::State x = m.rest_state(Vec3(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.5, 2)));
  const Vec3 n = Vec3(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 1.0).normalized();
  x.template segment<3>(3) = l * n;
  x.template segment<3>(6) = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5));
  Vec3 w(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  x.template segment<3>(9) = w - w.dot(n) * n;
  for (int i = 12; i < M::nx; ++i) x[i] = rng.uniform(-0.3, 0.3);
  return x;
}

template <class M>
typename M::Input random_input(const M& m, Random& rng) {
  typename M::Input u = m.hover_input();
  for (int i = 0; i < M::nu; ++i) u[i] += rng.uniform(-0.3, 0.3) * (std::abs(u[i]) > 1.0 ? 5.0 : 1.0);
  return u;
}

/// A quadratic tracking cost toward a rest state, for any model.
template <class M>
class Tracking final : public solver::TrajectoryCost<M> {
 public:
  using State = typename M::State;
  using Input = typename M::Input;
  Tracking(const State& xr, const Input& ur) : xr_(xr), ur_(ur) {
    q_.setConstant(1.0);
    q_.template head<3>().setConstant(50.0);
    r_.setConstant(0.1);
  }
  double stage(int, const State& x, const Input& u) const override {
    return 0.5 * (x - xr_).dot(q_.cwiseProduct(x - xr_)) + 0.5 * (u - ur_).dot(r_.cwiseProduct(u - ur_));
  }
  double terminal(const State& x) const override { return 10.0 * stage(0, x, ur_); }
  void stage_expansion(int, const State& x, const Input& u, solver::StageExpansion<M>& e) const override {
    e.lx = q_.cwiseProduct(x - xr_);
    e.lu = r_.cwiseProduct(u - ur_);
    e.lxx = q_.asDiagonal();
    e.luu = r_.asDiagonal();
    e.lux.setZero();
  }
  void terminal_expansion(const State& x, State& vx, typename M::StateMatrix& vxx) const override {
    vx = 10.0 * q_.cwiseProduct(x - xr_);
    vxx = (10.0 * q_).asDiagonal();
  }

 private:
  State xr_, q_;
  Input ur_, r_;
};

template <class M>
class EveryModel : public ::testing::Test {};
using Models = ::testing::Types<model::SlungFirstOrder, model::SlungTimeDelay>;
TYPED_TEST_SUITE(EveryModel, Models);

// The RK4 step's exact Jacobians against central differences of the step, at random states and
// inputs; step_jacobians' next state is step()'s up to rounding.
TYPED_TEST(EveryModel, StepJacobiansMatchFiniteDifferences) {
  using M = TypeParam;
  for (const char* name : {"gap", "free"}) {
    const Scenario sc = example(name);
    const M m = make_model(sc, static_cast<M*>(nullptr));
    Random rng(7);
    for (int trial = 0; trial < 25; ++trial) {
      const auto x = random_state(m, rng, sc.cable.length);
      const auto u = random_input(m, rng);
      const auto e = solver::numdiff::check_step(m, x, u, 0.05);
      EXPECT_LT(e.dx, 2e-6) << name << " trial " << trial;
      EXPECT_LT(e.du, 2e-6) << name << " trial " << trial;
      EXPECT_LT(e.next, 1e-12);
    }
  }
}

// A cost's expansion against its own values, for every model.
TYPED_TEST(EveryModel, TrackingCostExpansionMatchesItsValues) {
  using M = TypeParam;
  const Scenario sc = example("free");
  const M m = make_model(sc, static_cast<M*>(nullptr));
  const Tracking<M> cost(m.rest_state(sc.goal_load), m.hover_input());
  Random rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const auto x = random_state(m, rng, sc.cable.length);
    const auto u = random_input(m, rng);
    const auto e = solver::numdiff::check_stage<M>(cost, 0, x, u);
    EXPECT_LT(e.lx, 1e-6);
    EXPECT_LT(e.lu, 1e-6);
    EXPECT_EQ(e.symmetry, 0.0);
    EXPECT_GE(e.min_eigenvalue, -1e-9);
    EXPECT_LT(solver::numdiff::check_terminal<M>(cost, x), 1e-6);
  }
}

// The same iLQR moves the load 1 m on either model: converged, the load within 5 cm of the goal.
TYPED_TEST(EveryModel, IlqrMovesTheLoad) {
  using M = TypeParam;
  const Scenario sc = example("free");
  const M m = make_model(sc, static_cast<M*>(nullptr));
  const Vec3 goal = sc.start_load + Vec3(1.0, 0.5, 0.0);
  const Tracking<M> cost(m.rest_state(goal), m.hover_input());
  const int N = 80;
  solver::Ilqr<M> ilqr(m, N);
  solver::IlqrOptions opt;
  opt.max_iter = 100;
  const auto info = ilqr.solve(m.rest_state(sc.start_load), N, 0.05, cost, opt);
  EXPECT_TRUE(info.converged);
  EXPECT_FALSE(info.numerical_error);
  EXPECT_LT((ilqr.x_[N].template head<3>() - goal).norm(), 0.05);
  // The rollout is the model's: recomputing it from the inputs gives the same states.
  auto x = m.rest_state(sc.start_load);
  for (int k = 0; k < N; ++k) {
    typename M::State next;
    m.step(x, ilqr.u_[k], 0.05, next);
    x = next;
  }
  EXPECT_EQ((x - ilqr.x_[N]).cwiseAbs().maxCoeff(), 0.0);
}

// The dense inter-node states' Jacobians against differences of the dense states (theta in
// (0, 1)), on every model.
TYPED_TEST(EveryModel, DenseOutputJacobiansMatchFiniteDifferences) {
  using M = TypeParam;
  const Scenario sc = example("gap");
  const M m = make_model(sc, static_cast<M*>(nullptr));
  Random rng(9);
  for (int trial = 0; trial < 15; ++trial) {
    const auto x = random_state(m, rng, sc.cable.length);
    const auto u = random_input(m, rng);
    for (double theta : {0.2, 0.5, 0.8})
      EXPECT_LT(solver::numdiff::check_dense(m, x, u, 0.05, theta), 2e-6) << "trial " << trial << " theta " << theta;
  }
}

// The first-order model's hand-vectorized RK4 Jacobian chain agrees with the generic one
// (solver/rk4.hpp) on its own dynamics, node and inter-node states alike.
TEST(Rk4, FirstOrderChainAgreesWithTheGenericOne) {
  const Scenario sc = example("gap");
  const model::SlungFirstOrder m(model::FirstOrderParams::from(sc));
  Random rng(13);
  const double theta[2] = {0.3, 0.7};
  for (int trial = 0; trial < 10; ++trial) {
    const auto x = random_state(m, rng, sc.cable.length);
    const auto u = random_input(m, rng);
    model::State n1, n2, o1[2], o2[2];
    model::StateMatrix A1, A2, Aj1[2], Aj2[2];
    model::InputMatrix B1, B2, Bj1[2], Bj2[2];
    m.step_dense_jacobians(x, u, 0.05, 2, theta, n1, A1, B1, o1, Aj1, Bj1);
    solver::rk4_step_dense_jacobians(m, x, u, 0.05, 2, theta, n2, A2, B2, o2, Aj2, Bj2);
    EXPECT_LT((n1 - n2).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(solver::numdiff::rel_error(A1, A2), 1e-12);
    EXPECT_LT(solver::numdiff::rel_error(B1, B2), 1e-12);
    for (int j = 0; j < 2; ++j) {
      EXPECT_LT((o1[j] - o2[j]).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT(solver::numdiff::rel_error(Aj1[j], Aj2[j]), 1e-12);
      EXPECT_LT(solver::numdiff::rel_error(Bj1[j], Bj2[j]), 1e-12);
    }
  }
}

// The planner's augmented-Lagrangian cost (tracking, Huber, node, inter-node and input constraint
// terms) in mid-solve, through the same generic check.
// On both models: the time-delay model's stage also carries the delivered force's limits and a
// vehicle axis that depends on the input (its gradient in u goes through lu).
TYPED_TEST(EveryModel, PlannerCostExpansionMatchesItsValues) {
  using M = TypeParam;
  for (const char* name : {"gap", "zigzag"}) {
    Scenario sc = example(name);
    sc.planner.max_outer_iter = 4;
    plan::BasicPlanner<M> planner(sc);
    planner.set_time_budget(0.0);
    const plan::Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
    const auto& cost = planner.trajectory_cost();
    Random rng(5);
    for (int trial = 0; trial < 20; ++trial) {
      const int k = 1 + static_cast<int>(rng.integer(0, static_cast<std::int64_t>(p.u.size()) - 2));
      model::State x = p.x[static_cast<std::size_t>(k)];
      model::Input u = p.u[static_cast<std::size_t>(k)];
      for (int i = 0; i < model::kNx; ++i) x(i) += rng.uniform(-0.01, 0.01);
      const auto e = solver::numdiff::check_stage<M>(cost, k, x, u);
      EXPECT_LT(e.lx, 1e-4) << name << " stage " << k;
      EXPECT_LT(e.lu, 1e-4) << name << " stage " << k;
      EXPECT_GE(e.min_eigenvalue, -1e-6 * (1.0 + e.symmetry));
    }
    // And at every stage of the plan as it is, where the constraints near the obstacles act.
    for (int k = 1; k + 1 < static_cast<int>(p.u.size()); ++k) {
      const model::State& x = p.x[static_cast<std::size_t>(k)];
      const model::Input& u = p.u[static_cast<std::size_t>(k)];
      const auto e = solver::numdiff::check_stage<M>(cost, k, x, u);
      EXPECT_LT(e.lx, 1e-4) << name << " stage " << k;
      EXPECT_LT(e.lu, 1e-4) << name << " stage " << k;
    }
  }
}

}  // namespace
}  // namespace slung
