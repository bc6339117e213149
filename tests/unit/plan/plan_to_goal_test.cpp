// Complete plans (plan::plan_to_goal), the tension constraint and the statuses that mean what
// they say (docs/planner.md, "Plan to the goal").
#include <gtest/gtest.h>

#include <cmath>

#include "slung/control/reference.hpp"
#include "slung/core/error.hpp"
#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/planner.hpp"
#include "slung/scenes/single_scenes.hpp"
#include "slung/jobs/single.hpp"
#include "slung/sim/single.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::plan;
using model::Idx;

namespace {

using slung::test_support::example;

}  // namespace

// The tension of the planner's constraint is the model's (SlungFirstOrder::tension, from the
// dynamics), and its gradients match finite differences, at random states away from hover.
TEST(SafetyModel, TensionConstraintMatchesModelAndFiniteDifferences) {
  const Scenario sc = example("gap");
  const SafetyModel safety(sc, sc.planner);
  const model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  slung::Random rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    model::State x = m.rest_state(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(1, 2)));
    const Vec3 dir = Vec3(rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), 1.0).normalized();
    x.segment<3>(Idx::q) = sc.cable.length * dir;
    // Cable rate perpendicular to the cable (as the model keeps it) plus a small parallel part.
    Vec3 w(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    w -= 0.9 * w.dot(dir) * dir;
    x.segment<3>(Idx::w) = w;
    x.segment<3>(Idx::vL) = Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1));
    x(Idx::roll) = rng.uniform(-0.5, 0.5);
    x(Idx::pitch) = rng.uniform(-0.5, 0.5);
    const model::Input u(rng.uniform(5, 45), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
    EXPECT_NEAR(safety.tension(x, u), m.tension(x, u), 1e-9 * (1 + std::abs(m.tension(x, u))));
    model::State gx;
    model::Input gu;
    const double c = safety.tension_constraint(x, u, &gx, &gu);
    const double w_load = sc.load.mass * sc.gravity;
    EXPECT_NEAR(c, (m.tension(x, u) - sc.planner.min_tension_ratio * w_load) / w_load, 1e-9);
    const double h = 1e-6;
    for (int i = 0; i < model::kNx; ++i) {
      model::State xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      const double fd = (safety.tension_constraint(xp, u, nullptr, nullptr) -
                         safety.tension_constraint(xm, u, nullptr, nullptr)) / (2 * h);
      EXPECT_NEAR(gx(i), fd, 1e-6 * (1 + std::abs(fd))) << "state " << i;
    }
    for (int i = 0; i < model::kNu; ++i) {
      model::Input up = u, um = u;
      up(i) += h;
      um(i) -= h;
      const double fd = (safety.tension_constraint(x, up, nullptr, nullptr) -
                         safety.tension_constraint(x, um, nullptr, nullptr)) / (2 * h);
      EXPECT_NEAR(gu(i), fd, 1e-6 * (1 + std::abs(fd))) << "input " << i;
    }
  }
}

TEST(PlanToGoal, RestIndexIsTheFirstNodeOfALastingRest) {
  const model::SlungFirstOrder m{model::FirstOrderParams{}};
  const Vec3 goal(1, 2, 1);
  std::vector<model::State> x(6, m.rest_state(goal));
  EXPECT_EQ(rest_index(x, goal, 0.05, 0.05), 0);
  x[0].segment<3>(Idx::xL) += Vec3(0.2, 0, 0);
  x[2].segment<3>(Idx::vL) = Vec3(0, 0.1, 0);  // moving: rest starts after it
  EXPECT_EQ(rest_index(x, goal, 0.05, 0.05), 3);
  x[4].segment<3>(Idx::w) = Vec3(0.1, 0, 0);  // the vehicle swings (w x q = 0.12 m/s)
  EXPECT_EQ(rest_index(x, goal, 0.05, 0.05), 5);
  x[5].segment<3>(Idx::xL) += Vec3(0, 0, 0.06);  // the last node is off the goal: no rest
  EXPECT_EQ(rest_index(x, goal, 0.05, 0.05), -1);
}

// The examples and a 40 m move end at the goal at rest (the receding 80-step horizon did not:
// gap ended 0.24 m short), and the plan is cut at its first node of rest.
TEST(PlanToGoal, EndsAtTheGoalAtRest) {
  Scenario long_move = example("free");
  long_move.goal_load = long_move.start_load + Vec3(32, -24, 0.5);
  for (Scenario sc : {example("gap"), example("zigzag"), example("free"), long_move}) {
    const model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
    const Plan p = plan_to_goal(sc, m.rest_state(sc.start_load), sc.goal_load);
    ASSERT_EQ(p.info.status, Status::Solved) << sc.name << ": " << p.info.message;
    EXPECT_LE(p.info.final_distance, sc.planner.goal_tolerance) << sc.name;
    EXPECT_LE(p.info.final_speed, sc.planner.goal_speed_tolerance) << sc.name;
    ASSERT_EQ(p.x.size(), p.u.size() + 1);
    // Cut at the first node of lasting rest, judged (like the plan) on the inputs re-integrated at
    // 0.01 s: at rest from the last node only.
    const control::Reference ref = control::make_reference(m, p, 0.01);
    std::vector<model::State> nodes;
    for (std::size_t i = 0; i < ref.x.size(); i += 5) nodes.push_back(ref.x[i]);
    ASSERT_EQ(nodes.size(), p.x.size());
    EXPECT_EQ(rest_index(nodes, sc.goal_load, 0.9 * sc.planner.goal_tolerance, 0.9 * sc.planner.goal_speed_tolerance),
              static_cast<int>(nodes.size()) - 1)
        << sc.name;
    EXPECT_LE(p.info.max_violation, sc.planner.constraint_tol);
  }
}

// A horizon capped below what the move needs: feasible and converged, but not at the goal, so
// `goal_not_reached` (never `solved`), with the final distance in the message.
TEST(PlanToGoal, GoalNotReachedWhenTheDurationIsCapped) {
  Scenario sc = example("gap");
  sc.planner.max_duration = sc.planner.horizon * sc.planner.dt;  // 4 s: gap needs about 6
  const model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  const Plan p = plan_to_goal(sc, m.rest_state(sc.start_load), sc.goal_load);
  EXPECT_EQ(p.info.status, Status::GoalNotReached) << p.info.message;
  EXPECT_GT(p.info.final_distance + p.info.final_speed, 0.05);
  EXPECT_NE(p.info.message.find("from the goal"), std::string::npos) << p.info.message;
  EXPECT_NE(p.info.message.find("max_duration"), std::string::npos) << p.info.message;
  const Result r = jobs::plan_single(sc);
  EXPECT_EQ(r.status, Status::GoalNotReached) << r.message;
}

// An iteration budget that cannot be enough is `max_iterations`, not `infeasible` (the penalties
// never reached their cap), and says so.
TEST(Planner, ExhaustedBudgetIsMaxIterationsNotInfeasible) {
  Scenario sc = example("gap");
  sc.planner.max_outer_iter = 2;
  sc.planner.max_inner_iter = 2;
  Planner planner(sc);
  planner.set_time_budget(0.0);
  const Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  ASSERT_GT(p.info.max_violation, sc.planner.constraint_tol);
  EXPECT_EQ(p.info.status, Status::MaxIterations) << p.info.message;
  EXPECT_NE(p.info.message.find("below its cap"), std::string::npos) << p.info.message;
}

// Generated scenes (docs/planner.md): a small seeded subset of every family. Every `solved`
// result ends at the goal at rest and passes the dense check (checked again here on the
// trajectory `slung plan` writes); at most one failure per family in this subset.
TEST(PlanToGoal, GeneratedScenesEndAtTheGoalAtRest) {
  for (auto fam : scenes::kAllSingleFamilies) {
    int ok = 0, n = 0;
    for (std::uint64_t seed = 1001; seed <= 1008; ++seed) {
      const auto g = scenes::generate_single_scene(fam, seed);
      const Result r = jobs::plan_single(g.scenario);
      const auto chk = sim::check_single(g.scenario, r.trajectory);
      const double dist = (r.trajectory.load_position.back() - g.scenario.goal_load).norm();
      const double speed = r.trajectory.load_velocity.back().norm();
      ++n;
      if (r.status == Status::Solved) {
        EXPECT_TRUE(chk.ok) << g.scenario.name << ": " << chk.failure;
        EXPECT_LE(dist, g.scenario.planner.goal_tolerance) << g.scenario.name;
        EXPECT_LE(speed, g.scenario.planner.goal_speed_tolerance) << g.scenario.name;
        ok += chk.ok && dist <= g.scenario.planner.goal_tolerance;
      }
    }
    EXPECT_GE(ok, n - 1) << scenes::to_string(fam) << ": " << ok << "/" << n;
  }
}

TEST(SingleScenes, SeedsAreReproducibleAndValid) {
  for (auto fam : scenes::kAllSingleFamilies) {
    const auto a = scenes::generate_single_scene(fam, 42), b = scenes::generate_single_scene(fam, 42);
    EXPECT_EQ(a.yaml, b.yaml);
    EXPECT_NE(a.yaml, scenes::generate_single_scene(fam, 43).yaml);
    EXPECT_EQ(a.scenario.system, SystemKind::Single);
    EXPECT_EQ(scenes::single_family_from_string(scenes::to_string(fam)), fam);
  }
  const auto f = scenes::generate_single_scene(scenes::SingleFamily::Free, 5);
  EXPECT_GE(f.distance, 0.5 - 1e-9);
  EXPECT_LE(f.distance, 50.0 + 1e-9);
  EXPECT_TRUE(f.scenario.obstacles.empty());
  EXPECT_EQ(scenes::generate_single_scene(scenes::SingleFamily::Gap, 5).scenario.obstacles.size(), 2u);
}

// A 10^6 m tall cylinder beside the path (#12): cut to the flight slab, its ellipsoid is sound and
// the gap example still plans (it was `infeasible`: the uncut ellipsoid's 1/a^2 was lost in rounding).
TEST(PlanToGoal, VeryTallObstacleBesideThePath) {
  Scenario sc = example("gap");
  Obstacle tall;
  tall.shape = Obstacle::Shape::Cylinder;
  tall.center = Vec3(3.0, 3.5, 0.0);
  tall.radius = 0.3;
  tall.z_min = 0.0;
  tall.z_max = 1e6;
  sc.obstacles.push_back(tall);
  const Result r = jobs::plan_single(sc);
  EXPECT_EQ(r.status, Status::Solved) << r.message;
}

// The complete-plan search grows the horizon beyond the range of the scenario key
// (planner.horizon <= 2000, up to max_duration / dt): the planner checks the scenario's settings
// and runs the grown horizon (found by the property harness: a far start answered exit 2
// "planner.horizon: must be in [2, 2000], got 2400" once the settings table did the checks).
TEST(PlanToGoal, GrownHorizonBeyondTheKeyRangeIsAccepted) {
  const Scenario sc = example("free");
  plan::Planner grown(sc, 2400);
  EXPECT_EQ(grown.settings().horizon, 2400);
  Scenario bad = sc;
  bad.planner.horizon = 2400;  // as a scenario value it is out of range
  try {
    plan::Planner p(bad);
    ADD_FAILURE() << "accepted planner.horizon = 2400";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "planner.horizon");
  }
}
