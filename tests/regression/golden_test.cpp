// Golden iterates: iteration counts and costs of the examples as recorded on 2026-12-17 (commit
// 9f127bb; the single-vehicle values equal bench/README.md's session-3 generation), asserted with tolerances, so that a refactor that claims "same iterates" is checked
// (issues: single-vehicle plan-to-goal, architecture). The planners run without wall-time budget
// (iteration budgets only), so the numbers do not depend on the machine's load.
// Tolerances: iteration counts within max(2, 5 %), costs within 1e-4 relative (rounding differs
// between -march=native and portable builds; a changed algorithm moves them much further), the
// team's tension costs within 2 % (see PlansKeepTheirCosts).
// Re-record with  SLUNG_GOLDEN_PRINT=1 ./build/tests/test_regression --gtest_filter='Golden*'
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "slung/control/reference.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/planner.hpp"
#ifdef SLUNG_HAVE_TEAM
#include "slung/team/team_planner.hpp"
#endif
#include "support/test_support.hpp"

using namespace slung;

namespace {

using slung::test_support::example;

bool printing() { return std::getenv("SLUNG_GOLDEN_PRINT") != nullptr; }

void expect_iterations(int got, int golden, const std::string& what) {
  const int tol = std::max(2, static_cast<int>(std::ceil(0.05 * golden)));
  EXPECT_NEAR(got, golden, tol) << what;
}
void expect_cost(double got, double golden, const std::string& what, double rel = 1e-4) {
  EXPECT_NEAR(got, golden, rel * std::abs(golden)) << what;
}

struct SingleGolden {
  const char* name;
  int iterations, outer;
  double cost;
  int warm_replans, warm_iterations;  // replans every 0.1 s along the cold plan, warm-started
};

}  // namespace

class GoldenSingle : public ::testing::TestWithParam<SingleGolden> {};

TEST_P(GoldenSingle, ColdAndWarmPlansKeepTheirIterates) {
  const SingleGolden g = GetParam();
  const Scenario sc = example(g.name);
  plan::Planner planner(sc);
  planner.set_time_budget(0.0);
  const auto cold = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  ASSERT_EQ(cold.info.status, Status::Solved) << cold.info.message;
  // Warm replans every 0.1 s from the cold plan's own prediction (what the 10 Hz loop does).
  const control::Reference ref = control::make_reference(planner.model(), cold, 0.01);
  plan::Plan prev = cold;
  int replans = 0, warm_iters = 0;
  for (int i = 1; 0.1 * i <= ref.t_end() - 0.5; ++i) {
    model::State xs;
    model::Input us;
    ref.sample(0.1 * i, xs, us);
    plan::Plan q = planner.plan(xs, sc.goal_load, 0.1 * i, &prev);
    ++replans;
    warm_iters += q.info.iterations;
    prev = std::move(q);
  }
  if (printing())
    std::printf("GOLDEN {\"%s\", %d, %d, %.6f, %d, %d},\n", g.name, cold.info.iterations, cold.info.outer_iterations,
                cold.info.cost, replans, warm_iters);
  expect_iterations(cold.info.iterations, g.iterations, "cold iLQR iterations");
  expect_iterations(cold.info.outer_iterations, g.outer, "cold AL iterations");
  expect_cost(cold.info.cost, g.cost, "cold cost");
  EXPECT_EQ(replans, g.warm_replans);
  expect_iterations(warm_iters, g.warm_iterations, "warm iLQR iterations in all");
}

INSTANTIATE_TEST_SUITE_P(Examples, GoldenSingle,
                         // Re-recorded when the position cost became Huber beyond 3 m (costs not
                         // comparable with before), the planner got its minimum-tension constraint
                         // and the thrust/tilt back-off, and iLQR stopped calling a short step's small
                         // decrease convergence (docs/planner.md, "Plan to the goal").
                         ::testing::Values(SingleGolden{"gap", 51, 13, 6299.836070, 35, 74},
                                           SingleGolden{"zigzag", 47, 12, 8040.852851, 35, 124},
                                           SingleGolden{"free", 20, 8, 3643.948146, 35, 57}),
                         [](const auto& info) { return std::string(info.param.name); });

#ifdef SLUNG_HAVE_TEAM
struct TeamGolden {
  const char* name;
  double load_cost, tension_cost, room;
  int socp_passes;
};

class GoldenTeam : public ::testing::TestWithParam<TeamGolden> {};

TEST_P(GoldenTeam, PlansKeepTheirCosts) {
  const TeamGolden g = GetParam();
  const auto r = team::plan_team(example(g.name));
  ASSERT_TRUE(r.ok()) << r.result.message;
  if (printing())
    std::printf("GOLDEN {\"%s\", %.6f, %.6f, %.4f, %d},\n", g.name, r.load.cost, r.tension.cost, r.load.team_clearance,
                r.tension.socp_passes);
  expect_cost(r.load.cost, g.load_cost, "load cost");
  // Problem 3 is linearized around Algorithm 5's best sample: rounding that differs between CPUs
  // (an AMD AVX2/FMA build against the recording machine's) can pick another sample of almost the
  // same cost and move the tension optimum by about 1 % (team_narrow 1.1 %, team_cluttered
  // 0.02 %); a changed algorithm moves it much further.
  expect_cost(r.tension.cost, g.tension_cost, "tension cost", 0.02);
  EXPECT_NEAR(r.load.team_clearance, g.room, 1e-4);
  EXPECT_EQ(r.tension.socp_passes, g.socp_passes);
}

INSTANTIATE_TEST_SUITE_P(Examples, GoldenTeam,
                         ::testing::Values(// re-recorded when the load map learned the world's side walls (team_four: again with
                                           // Problem 3 solved without iterative refinement, 2e-4 relative)
                                           // (team_cluttered now plans at half room, team_four at full room;
                                           // re-recorded with the free cones and with the project's one
                                           // random generator in the load and tension sampling;
                                           // team_narrow's load cost again when Problem 2 on box
                                           // corridors became one QP per axis: 4e-4 lower, its
                                           // objective is 1e-7 of the sample's that scales it)
                                           TeamGolden{"team_cluttered", 34.455821, 5.230623, 0.2707, 1},
                                           TeamGolden{"team_narrow", 0.167463, 0.495677, 0.2707, 1},
                                           TeamGolden{"team_four", 54.885000, 2.617194, 0.5578, 1}),
                         [](const auto& info) { return std::string(info.param.name); });
#endif
