// plan_team regression: the team examples plan `solved` and pass the independent dense checker;
// each failing stage is reported with its status and name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "slung/core/error.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/team/team_planner.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::team;

namespace {

using slung::test_support::example;

void expect_solved(const std::string& name) {
  const Scenario sc = example(name);
  const auto r = plan_team(sc);
  ASSERT_EQ(r.result.status, Status::Solved) << name << ": " << r.result.message;
  EXPECT_EQ(r.failed_stage, "");
  EXPECT_TRUE(r.check.ok());
  const auto* pm = r.result.metrics_as<TeamPlanMetrics>();
  ASSERT_TRUE(pm && pm->check);
  const TeamCheckMetrics& m = *pm->check;
  EXPECT_TRUE(m.passed);
  EXPECT_GE(m.min_separation_m.value(), sc.team.min_separation);
  EXPECT_GE(m.min_clearance_vehicle_m.value(), 0.0);
  EXPECT_GE(m.min_tension_n, r.tension_min);
  EXPECT_LE(m.max_tension_n, r.tension_max);
  // sampled result
  const auto& tr = r.result.trajectory;
  const int n = sc.team.count;
  EXPECT_EQ(r.result.system, "team");
  ASSERT_EQ(static_cast<int>(tr.vehicles.size()), n);
  ASSERT_EQ(static_cast<int>(tr.cables.size()), n);
  const double tf = sc.team_planner.segments * sc.team_planner.segment_duration;
  EXPECT_NEAR(tr.t.back(), tf, 1e-9);
  EXPECT_EQ(tr.size(), static_cast<std::size_t>(std::lround(tf / 0.01)) + 1);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(tr.vehicles[i].position.size(), tr.size());
    EXPECT_EQ(tr.vehicles[i].attitude.size(), tr.size());
    EXPECT_EQ(tr.cables[i].tension.size(), tr.size());
  }
  // start and goal: load at rest, formation
  EXPECT_NEAR((tr.load_position.front() - sc.start_load).norm(), 0.0, 1e-6);
  EXPECT_NEAR((tr.load_position.back() - sc.goal_load).norm(), 0.0, 1e-6);
  EXPECT_NEAR(tr.load_velocity.back().norm(), 0.0, 1e-6);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(tr.vehicles[i].velocity.front().norm(), 0.0, 1e-6);
    EXPECT_NEAR(tr.vehicles[i].velocity.back().norm(), 0.0, 1e-6);
  }
  // timings and extras for the CLI / viewer
  const auto* timing = r.result.timing_as<TeamPlanTiming>();
  ASSERT_TRUE(timing && timing->stages_ms);
  for (const char* k : {"map", "astar", "load_sampling", "load_qp", "tension_sampling", "tension_sectors",
                        "tension_socp", "flatness", "checker"})
    EXPECT_TRUE(timing->stage(k)) << k;
  EXPECT_GT(timing->total_ms, 0.0);
  const ResultExtras& ex = r.result.extras;
  ASSERT_TRUE(ex.corridors && ex.sectors && ex.tension_bounds);
  EXPECT_EQ(ex.corridors->size(), static_cast<std::size_t>(sc.team_planner.segments));
  EXPECT_EQ(ex.sectors->size(),
            static_cast<std::size_t>(n * sc.team_planner.segments * TensionSettings{}.sector_pieces));
  EXPECT_EQ(ex.sectors->at(0).vertices.size(), static_cast<std::size_t>(sc.team_planner.sector_vertices));
  EXPECT_NEAR(ex.tension_bounds->max.value(), r.tension_max, 1e-12);
}

}  // namespace

TEST(TeamPlanner, ClutteredSolvedAndChecked) { expect_solved("team_cluttered"); }
TEST(TeamPlanner, NarrowSolvedAndChecked) { expect_solved("team_narrow"); }
TEST(TeamPlanner, FourVehiclesSolvedAndChecked) { expect_solved("team_four"); }

// team_cluttered's close pair leaves a 1.4 m gap: linearized around the seed's shifted start
// formation Problem 3 is infeasible; Algorithm 5 around the formation fitted to the sectors gives a
// collision-free initialization and a solved, checked plan in which the team shrinks toward the
// load (TensionSettings::centre_fit).
TEST(TeamPlanner, SectorFittedCentresPassTheGap) {
  Scenario sc = example("team_cluttered");
  double yl = 0, yr = 0, rad = 0;
  for (auto& o : sc.obstacles) {
    if (o.name == "left") yl = o.center.y(), rad = o.radius;
    if (o.name == "right") yr = o.center.y();
  }
  ASSERT_NEAR(yl - yr - 2 * rad, 1.4, 1e-9);
  TeamPlanSettings never;  // the seed's pipeline: shifted start, its tension bounds, no room
  never.tension.centre_fit = CentreFit::Never;
  never.team_room = false;
  never.physical_tension_bounds = false;
  never.tension.sector_pieces = 1;              // one sector per segment,
  never.tension.per_vehicle_sectors = false;    // shared by all vehicles,
  never.tension.rigid_reference = false;        // no formation references
  const auto a = plan_team(sc, never);
  // (infeasible at the tension stage on the A* paths before 2026-12-18; the shortest path
  // without corner cutting passes the gap where the seed's pipeline solves too)
  if (!a.ok()) {
    EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  }
  EXPECT_FALSE(a.tension.centres_fitted);
  const auto b = plan_team(sc);  // default: Retry
  ASSERT_EQ(b.result.status, Status::Solved) << b.result.message;
  EXPECT_TRUE(b.tension.centres_fitted);
  EXPECT_TRUE(b.tension.initial_feasible);
  EXPECT_TRUE(b.check.ok());
  EXPECT_GE(b.check.metrics.min_separation_m.value(), sc.team.min_separation);
  // The regular formation (one vehicle leading) is wider than the gap with the vehicles' radii;
  // in the gap the team is narrower than that: it changed shape (shrank toward the load, or
  // turned and stretched) instead of keeping its formation.
  const auto& tr = b.result.trajectory;
  const double formation_R = sc.cable.length * std::cos(b.formation_elevation);
  const double regular_width = 2.0 * formation_R * std::sin(M_PI / 3.0) + 2.0 * sc.vehicle.radius;
  ASSERT_GT(regular_width, 1.4);
  double widest_in_gap = 0.0;
  int in_gap = 0;
  for (std::size_t q = 0; q < tr.size(); ++q) {
    double lo = 1e9, hi = -1e9;
    bool any = false;
    for (const auto& v : tr.vehicles) {
      const Vec3& p = v.position[q];
      lo = std::min(lo, p.y());
      hi = std::max(hi, p.y());
      any = any || std::abs(p.x() - 7.5) < rad;
    }
    if (!any) continue;
    ++in_gap;
    widest_in_gap = std::max(widest_in_gap, hi - lo + 2.0 * sc.vehicle.radius);
  }
  EXPECT_GT(in_gap, 10);
  EXPECT_LT(widest_in_gap, 1.4) << "regular formation " << regular_width << " m wide";
}

TEST(TeamPlanner, FailingStagesAreNamed) {
  {  // no path for the load: a wall across the world
    Scenario sc = example("team_cluttered");
    Obstacle wall;
    wall.shape = Obstacle::Shape::Box;
    wall.min = Vec3(5, -10, -1);
    wall.max = Vec3(5.5, 10, 10);
    sc.obstacles = {wall};
    const auto r = plan_team(sc);
    EXPECT_NE(r.result.status, Status::Solved);
    EXPECT_EQ(r.failed_stage, "astar") << r.result.message;
  }
  {  // a gap the load fits through but the team does not, not even in file (1.04 m now passes in
     // file): a 0.6 m gap, narrower than a vehicle with its margins, and a load inflated by only
     // 5 cm: the tension SOCP is infeasible
    Scenario sc = example("team_narrow");
    sc.obstacles[0].min.y() = 0.30;
    sc.obstacles[1].max.y() = -0.30;
    TeamPlanSettings thin;
    thin.load.inflation_margin = 0.05;
    const auto r = plan_team(sc, thin);
    EXPECT_EQ(r.result.status, Status::Infeasible);
    EXPECT_EQ(r.failed_stage.rfind("tension_", 0), 0u) << r.failed_stage << ": " << r.result.message;
  }
  {  // a tilt limit the plan cannot meet: found by the dense checker, not by the planner
    Scenario sc = example("team_narrow");
    sc.vehicle.max_tilt = 2.0 * M_PI / 180.0;
    const auto r = plan_team(sc);
    EXPECT_EQ(r.result.status, Status::Infeasible);
    EXPECT_EQ(r.failed_stage, "checker");
    EXPECT_NE(r.result.message.find("tilt"), std::string::npos) << r.result.message;
  }
  {  // bad input throws
    Scenario sc = example("team_narrow");
    sc.team.count = 1;
    EXPECT_THROW(plan_team(sc), InvalidInput);
  }
}

// Success rate vs number of samples (docs/team_tension.md): not a test, a measurement. Run with
//   test_team --gtest_also_run_disabled_tests --gtest_filter='TeamPlanner.DISABLED_SuccessRate*'
TEST(TeamPlanner, DISABLED_SuccessRateVsSamples) {
  // the default (Planes, Retry: shifted start, fitted centres, then the seed's sphere form) only;
  // docs/team_tension.md also lists the single-form configurations measured before.
  const std::pair<RelativeSectorForm, CentreFit> configs[] = {{RelativeSectorForm::Planes, CentreFit::Retry}};
  for (const auto& [form, fit] : configs)
  for (const char* name : {"team_cluttered", "team_narrow"})
    for (int samples : {500, 2000, 5000, 20000}) {
      TeamPlanSettings set;
      set.tension.relative_form = form;
      set.tension.centre_fit = fit;
      int solved = 0;
      std::vector<double> ms;
      std::map<std::string, int> failed;
      const int seeds = 20;
      for (int seed = 1; seed <= seeds; ++seed) {
        Scenario sc = example(name);
        sc.team_planner.samples = samples;
        sc.team_planner.seed = static_cast<std::uint64_t>(seed);
        const auto r = plan_team(sc, set);
        solved += r.ok() ? 1 : 0;
        if (!r.ok()) failed[r.failed_stage] += 1;
        ms.push_back(r.result.timing_as<TeamPlanTiming>()->total_ms);
      }
      std::sort(ms.begin(), ms.end());
      std::string why;
      for (const auto& [k, v] : failed) why += " " + k + ":" + std::to_string(v);
      std::printf("%s %s %s samples %5d: solved %2d/%d  total_ms median %.1f  failed%s\n",
                  form == RelativeSectorForm::Planes ? "planes" : "sphere", fit == CentreFit::Retry ? "retry" : "always",
                  name, samples, solved, seeds,
                  ms[ms.size() / 2], why.c_str());
    }
}
