// Formation baseline of seed 4.2.4 after its ref. [45] (formation_baseline.hpp): the x-y QP's
// constraints hold on the sampled trajectory (leash, cable length, separation, obstacle
// clearance), it is deterministic, and a baseline flight of a team example does not collide.
// Design: docs/team_control.md, "Formation baseline".
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <variant>

#include "slung/core/error.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/team/formation_baseline.hpp"
#include "slung/team/team_sim.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::team;

namespace {
using slung::test_support::flown;
}  // namespace

namespace {

using slung::test_support::example;

const TeamPlanResult& plan_of(const std::string& name) {
  static std::map<std::string, TeamPlanResult> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, plan_team(example(name))).first;
  return it->second;
}

}  // namespace

TEST(TeamFormationBaselineQp, HorizontalSupportOfTheShapes) {
  Obstacle c;
  c.shape = Obstacle::Shape::Cylinder;
  c.center = Vec3(1, 2, 0);
  c.radius = 0.5;
  c.z_min = 0.0;
  c.z_max = 2.0;
  EXPECT_NEAR(horizontal_support(c, Eigen::Vector2d(1, 0), 0.5, 1.0), 1.5, 1e-12);
  EXPECT_EQ(horizontal_support(c, Eigen::Vector2d(1, 0), 2.5, 3.0), -std::numeric_limits<double>::infinity());
  Obstacle b;
  b.shape = Obstacle::Shape::Box;
  b.min = Vec3(0, 0, 0);
  b.max = Vec3(2, 1, 3);
  const Eigen::Vector2d d = Eigen::Vector2d(1, -1).normalized();
  EXPECT_NEAR(horizontal_support(b, d, 0, 1), 2.0 * d.x(), 1e-12);  // corner (2, 0)
  Obstacle e;
  e.shape = Obstacle::Shape::Ellipsoid;
  e.center = Vec3(0, 0, 1);
  e.semi_axes = Vec3(2, 1, 1);
  e.yaw = M_PI / 2;  // long axis along y
  EXPECT_NEAR(horizontal_support(e, Eigen::Vector2d(0, 1), 0, 2), 2.0, 1e-12);
  EXPECT_NEAR(horizontal_support(e, Eigen::Vector2d(1, 0), 0, 2), 1.0, 1e-12);
  // band above the centre: the cross-section at z = 1.6 is scaled by sqrt(1 - 0.36) = 0.8
  EXPECT_NEAR(horizontal_support(e, Eigen::Vector2d(0, 1), 1.6, 3.0), 1.6, 1e-12);
  EXPECT_EQ(horizontal_support(e, Eigen::Vector2d(0, 1), 2.1, 3.0), -std::numeric_limits<double>::infinity());
  // brute force against points of the ellipsoid inside the band
  double best = -1e9;
  for (int i = 0; i <= 2000; ++i)
    for (int j = 0; j <= 400; ++j) {
      const double th = M_PI * i / 2000, ph = 2 * M_PI * j / 400;
      const Vec3 u(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      const Vec3 x(-1.0 * u.y(), 2.0 * u.x(), 1.0 + u.z());  // yaw 90 deg: body x -> world y
      if (x.z() >= 1.3 && x.z() <= 1.9) best = std::max(best, Eigen::Vector2d(0.6, 0.8).dot(x.head<2>()));
    }
  EXPECT_NEAR(horizontal_support(e, Eigen::Vector2d(0.6, 0.8), 1.3, 1.9), best, 1e-3);
  EXPECT_GE(horizontal_support(e, Eigen::Vector2d(0.6, 0.8), 1.3, 1.9), best - 1e-12);
}

class FormationExamples : public ::testing::TestWithParam<const char*> {};

TEST_P(FormationExamples, ConstraintsHoldOnTheSampledTrajectory) {
  const std::string name = GetParam();
  const Scenario sc = example(name);
  const TeamPlanResult& plan = plan_of(name);
  ASSERT_TRUE(plan.ok()) << plan.result.message;
  const FormationBaselineResult fb = formation_baseline(sc, plan);
  const FormationBaselineSummary fs = fb.summary();
  std::printf("%s: %s\n   max offset %.3f m, separation %.3f m, planes %d obstacle / %d cable, %d QP iterations, "
              "%.1f ms\n",
              name.c_str(), fb.message.c_str(), fs.max_offset_m, fs.separation_m, fs.obstacle_planes, fs.cable_planes,
              fs.qp_iterations, fs.total_ms);
  ASSERT_TRUE(fb.ok()) << fb.message;
  const Trajectory& tr = fb.trajectory;
  const Trajectory& nom = plan.result.trajectory;
  ASSERT_EQ(tr.size(), nom.size());
  const int n = sc.team.count;
  const double l = sc.cable.length;
  double max_off = 0.0, min_sep = 1e9, min_clear = 1e9, min_cable_clear = 1e9, max_start_err = 0.0;
  for (std::size_t s = 0; s < tr.size(); ++s) {
    ASSERT_EQ(tr.load_position[s], nom.load_position[s]);  // the same load trajectory
    Vec3 Tsum = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      const Vec3 p = tr.vehicles[i].position[s], xl = tr.load_position[s];
      const Vec3 d = p - xl;
      EXPECT_NEAR(d.norm(), l, 1e-9) << "cable length, vehicle " << i << " t " << tr.t[s];
      EXPECT_GT(d.z(), 0.0);
      max_off = std::max(max_off, d.head<2>().norm());
      EXPECT_LE(d.head<2>().norm(), fb.max_offset + 1e-6) << "leash, vehicle " << i << " t " << tr.t[s];
      for (int j = 0; j < i; ++j) {
        const double h = (p - tr.vehicles[j].position[s]).head<2>().norm();
        min_sep = std::min(min_sep, h);
        EXPECT_GE(h, fb.separation - 1e-6) << "separation " << i << "-" << j << " t " << tr.t[s];
      }
      for (const auto& ob : sc.obstacles) {
        min_clear = std::min(min_clear, geometry::signed_distance(ob, p) - sc.vehicle.radius);
        min_cable_clear = std::min(min_cable_clear, geometry::segment_signed_distance(ob, xl, p, 0.05) - sc.cable.radius);
      }
      Tsum += tr.cables[i].tension[s];
      // tension along the cable
      EXPECT_LT((tr.cables[i].tension[s].normalized() - d / l).norm(), 1e-9);
    }
    EXPECT_NEAR(Tsum.z(), sc.load.mass * sc.gravity, 1e-9);  // static shares carry the weight
  }
  for (int i = 0; i < n; ++i) {
    max_start_err = std::max(max_start_err, (tr.vehicles[i].position.front() - nom.vehicles[i].position.front()).norm());
    max_start_err = std::max(max_start_err, (tr.vehicles[i].position.back() - nom.vehicles[i].position.back()).norm());
    EXPECT_LT(tr.vehicles[i].velocity.front().norm(), 1e-6);
    EXPECT_LT(tr.vehicles[i].velocity.back().norm(), 1e-6);
  }
  std::printf("   max offset %.3f m (r_max %.3f), min horizontal separation %.3f m, min vehicle clearance %.3f m, "
              "min cable clearance %.3f m, start/end error %.1e m\n",
              max_off, fb.max_offset, min_sep, min_clear, min_cable_clear, max_start_err);
  EXPECT_LT(max_start_err, 1e-6);  // formation positions at start and end
  EXPECT_LT(fb.max_offset, l);
  EXPECT_GE(min_clear, 0.0);  // vehicle spheres clear of obstacles
  if (fb.cable_planes == fb.obstacle_planes) {
    EXPECT_GE(min_cable_clear, 0.0);
  }
  // thrust/attitude consistent with the polynomial accelerations: the reference acceleration of
  // the vehicle equation matches finite differences of the sampled velocity
  const TeamReference ref = make_team_reference(tr, sc.vehicle.mass, sc.gravity);
  const double dt = tr.t[1] - tr.t[0];
  double max_acc_err = 0.0;
  for (int i = 0; i < n; ++i)
    for (std::size_t s = 1; s + 1 < tr.size(); s += 7) {
      const Vec3 fd = (tr.vehicles[i].velocity[s + 1] - tr.vehicles[i].velocity[s - 1]) / (2 * dt);
      max_acc_err = std::max(max_acc_err, (ref.acceleration[i][s] - fd).norm());
    }
  EXPECT_LT(max_acc_err, 1e-3);
}

TEST_P(FormationExamples, Deterministic) {
  const std::string name = GetParam();
  const Scenario sc = example(name);
  const TeamPlanResult& plan = plan_of(name);
  ASSERT_TRUE(plan.ok());
  const FormationBaselineResult a = formation_baseline(sc, plan), b = formation_baseline(sc, plan);
  ASSERT_TRUE(a.ok()) << a.message;
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (int i = 0; i < sc.team.count; ++i)
    for (std::size_t s = 0; s < a.trajectory.size(); ++s)
      ASSERT_EQ(a.trajectory.vehicles[i].position[s], b.trajectory.vehicles[i].position[s]);
}

INSTANTIATE_TEST_SUITE_P(Team, FormationExamples, ::testing::Values("team_narrow", "team_cluttered", "team_four"));

// Sensitivity of the comparison to the baseline's free choices (leash radius, cost order), seed 1
// (slow; --gtest_also_run_disabled_tests --gtest_filter='*PrintSensitivity*').
TEST(TeamFormationBaselineQp, DISABLED_PrintSensitivity) {
  for (const char* name : {"team_narrow", "team_cluttered", "team_four"}) {
    const Scenario sc = example(name);
    const TeamPlanResult& plan = plan_of(name);
    ASSERT_TRUE(plan.ok());
    const double proposed = flown(fly_team(sc, plan.result.trajectory, 1)).load_rmse;
    for (double rmax : {0.5, 0.6, -1.0})
      for (int order : {3, 4}) {
        FormationBaselineSettings st;
        st.max_offset = rmax;
        st.cost_order = order;
        const FormationBaselineResult fb = formation_baseline(sc, plan, st);
        if (!fb.ok()) {
          std::printf("SENS %s r_max %.3f order %d: %s\n", name, fb.max_offset, order, fb.message.c_str());
          continue;
        }
        TeamSimSettings ts;
        ts.stop_on_collision = false;
        const Result r = fly_team(sc, fb.trajectory, 1, ts);
        const TeamSimMetrics& m = flown(r);
        const Vec3 lp = m.rmse.load.position;
        std::printf("SENS %s r_max %.3f order %d: load %.4f / %.4f / %.4f norm %.4f ratio %.1f slack %lld %s, "
                    "force residual rms %.2f N\n",
                    name, fb.max_offset, order, lp[0], lp[1], lp[2], m.load_rmse, m.load_rmse / proposed,
                    m.slack_events, std::string(to_string(r.status)).c_str(), fb.rms_load_force_residual);
      }
  }
}

TEST(TeamFormationBaselineQp, BadInput) {
  const Scenario sc = example("team_four");
  const TeamPlanResult& plan = plan_of("team_four");
  FormationBaselineSettings st;
  st.max_offset = 1.2 * sc.cable.length;  // must be < l
  EXPECT_THROW(formation_baseline(sc, plan, st), InvalidInput);
  st = FormationBaselineSettings{};
  st.degree = 4;  // < 2 r - 1 for jerk
  EXPECT_THROW(formation_baseline(sc, plan, st), InvalidInput);
  TeamPlanResult failed;
  failed.result.status = Status::Infeasible;
  EXPECT_THROW(formation_baseline(sc, failed, FormationBaselineSettings{}), InvalidInput);
}

// A baseline flight of a team example does not collide and tracks visibly worse than the plan.
TEST(TeamFormationBaselineQp, Team4FliesWithoutCollision) {
  const Scenario sc = example("team_four");
  const TeamPlanResult& plan = plan_of("team_four");
  ASSERT_TRUE(plan.ok());
  const FormationBaselineResult fb = formation_baseline(sc, plan);
  ASSERT_TRUE(fb.ok()) << fb.message;
  const Result b = fly_team(sc, fb.trajectory, 1);
  const Result p = fly_team(sc, plan.result.trajectory, 1);
  std::printf("team_four seed 1: baseline %s (%s), load RMSE %.4f m; proposed %.4f m\n",
              std::string(to_string(b.status)).c_str(), b.message.c_str(), flown(b).load_rmse, flown(p).load_rmse);
  EXPECT_NE(b.status, Status::Collision) << b.message;
  EXPECT_NE(b.status, Status::Diverged) << b.message;
  ASSERT_TRUE(flown(b).min_clearance.vehicle.has_value());
  EXPECT_GT(*flown(b).min_clearance.vehicle, 0.0);
  // null: no obstacle ever within a cable's reach of the load
  if (const auto cable = flown(b).min_clearance.cable) {
    EXPECT_GT(*cable, 0.0);
  }
  EXPECT_GT(flown(b).min_inter_vehicle_distance, 2 * sc.vehicle.radius);
  EXPECT_GT(flown(b).load_rmse, 2.0 * flown(p).load_rmse);
}

// RMSE tables of docs/team_control.md (slow; run with --gtest_also_run_disabled_tests
// --gtest_filter='*PrintRmseTables*'). Collisions are recorded but the flight goes on
// (stop_on_collision = false) so that every RMSE covers the whole flight.
TEST(TeamFormationBaselineQp, DISABLED_PrintRmseTables) {
  for (const char* name : {"team_narrow", "team_cluttered", "team_four"}) {
    const Scenario sc = example(name);
    const TeamPlanResult& plan = plan_of(name);
    ASSERT_TRUE(plan.ok());
    const FormationBaselineResult fb = formation_baseline(sc, plan);
    const Trajectory stat = formation_static_trajectory(sc, plan.result.trajectory);
    std::printf("%s: formation QP %s\n", name, fb.message.c_str());
    TeamSimSettings st;
    st.stop_on_collision = false;
    for (int m = 0; m < 3; ++m) {
      if (m == 1 && !fb.ok()) continue;
      const Trajectory& ref = m == 0 ? plan.result.trajectory : m == 1 ? fb.trajectory : stat;
      const char* method = m == 0 ? "proposed" : m == 1 ? "formation" : "formation_static";
      for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const Result r = fly_team(sc, ref, seed, st);
        const TeamSimMetrics& mt = flown(r);
        auto ax = [&](const Vec3& v) { return fmt::format("{:.4f} {:.4f} {:.4f}", v[0], v[1], v[2]); };
        auto opt = [](const std::optional<double>& v) { return v ? fmt::format("{}", *v) : std::string("null"); };
        std::printf("TABLE %s %s %d %s | load %s | vel %s | veh %s | norm %.4f | slack %lld | clr %s %s | sep %.3f | "
                    "T %.2f..%.2f | coll %s\n",
                    name, method, static_cast<int>(seed), std::string(to_string(r.status)).c_str(),
                    ax(mt.rmse.load.position).c_str(), ax(mt.rmse.load.velocity).c_str(),
                    ax(mt.vehicle_rmse_axis).c_str(), mt.load_rmse, mt.slack_events,
                    opt(mt.min_clearance.vehicle).c_str(), opt(mt.min_clearance.cable).c_str(),
                    mt.min_inter_vehicle_distance, mt.min_cable_tension, mt.max_cable_tension,
                    opt(mt.collision_time).c_str());
      }
    }
  }
}
