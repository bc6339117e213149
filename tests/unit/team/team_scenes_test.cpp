// Seeded scene generators (docs/team_benchmark.md) and the team planner on a small subset of
// generated scenes: every answer is either solved and densely checked, or not solved with its
// stage named; the elastic copy of Problem 3 agrees with the real solve.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "slung/geometry/shapes.hpp"
#include "slung/scenes/team_scenes.hpp"
#include "slung/team/team_planner.hpp"

using namespace slung;
using namespace slung::team;
using scenes::TeamFamily;

namespace {

double cyl_gap(const Obstacle& a, const Obstacle& b) {
  return (a.center.head<2>() - b.center.head<2>()).norm() - a.radius - b.radius;
}

}  // namespace

TEST(TeamScenes, DeterministicValidAndAsSpecified) {
  for (TeamFamily f : scenes::kAllTeamFamilies) {
    EXPECT_EQ(scenes::team_family_from_string(scenes::to_string(f)), f);
    for (std::uint64_t seed : {1ull, 2ull, 77ull, 123456789ull}) {
      const auto g = scenes::generate_team_scene(f, seed);
      EXPECT_EQ(g.yaml, scenes::generate_team_scene(f, seed).yaml) << "reproducible";
      const Scenario& sc = g.scenario;  // parsed by the strict reader: valid
      EXPECT_EQ(sc.system, SystemKind::Team);
      EXPECT_EQ(sc.team.count, g.vehicles);
      EXPECT_TRUE(sc.world.has_bounds);
      for (const auto& o : sc.obstacles) {
        EXPECT_GE(geometry::signed_distance(o, sc.start_load), 1.0) << g.scenario.name;
        EXPECT_GE(geometry::signed_distance(o, sc.goal_load), 1.0) << g.scenario.name;
      }
      switch (f) {
        case TeamFamily::Cylinders:
        case TeamFamily::CylindersTight:
        case TeamFamily::Six: {
          const double gap = f == TeamFamily::Cylinders ? 2.0 : f == TeamFamily::Six ? 2.5 : 1.6;
          EXPECT_GE(sc.obstacles.size(), 2u);
          EXPECT_LE(sc.obstacles.size(), 6u);
          EXPECT_NEAR((sc.goal_load - sc.start_load).norm(), 12.0, 1e-9);
          for (std::size_t a = 0; a < sc.obstacles.size(); ++a) {
            EXPECT_GE(sc.obstacles[a].radius, 0.3 - 1e-4);
            EXPECT_LE(sc.obstacles[a].radius, 0.5 + 1e-4);
            EXPECT_GE(geometry::signed_distance(sc.obstacles[a], sc.start_load), 1.5 - 1e-3);
            for (std::size_t b = 0; b < a; ++b) EXPECT_GE(cyl_gap(sc.obstacles[a], sc.obstacles[b]), gap - 1e-3);
          }
          EXPECT_EQ(g.vehicles, f == TeamFamily::Six ? 6 : f == TeamFamily::CylindersTight ? 3 : g.vehicles);
          break;
        }
        case TeamFamily::Passage:
        case TeamFamily::Window: {  // two boxes spanning the world's height, the gap between them
          ASSERT_EQ(sc.obstacles.size(), 2u);
          const auto &lo = sc.obstacles[0], &hi = sc.obstacles[1];
          const double w = hi.min.y() - lo.max.y();
          EXPECT_GE(w, f == TeamFamily::Window ? 1.0 : 1.5);
          EXPECT_LE(w, f == TeamFamily::Window ? 1.5 : 2.5);
          EXPECT_NEAR(lo.min.y(), sc.world.lower.y(), 1e-9);
          EXPECT_NEAR(hi.max.y(), sc.world.upper.y(), 1e-9);
          EXPECT_NEAR(lo.max.z(), sc.world.upper.z(), 1e-9);
          break;
        }
        case TeamFamily::Forest:
          for (std::size_t a = 0; a < sc.obstacles.size(); ++a)
            for (std::size_t b = 0; b < a; ++b) EXPECT_GE(cyl_gap(sc.obstacles[a], sc.obstacles[b]), 0.9 - 1e-3);
          break;
        case TeamFamily::Free: {
          EXPECT_TRUE(sc.obstacles.empty());
          const double d = (sc.goal_load - sc.start_load).norm();
          EXPECT_GE(d, 2.0 - 1e-3);
          EXPECT_LE(d, 30.0 + 1e-3);
          break;
        }
      }
    }
  }
  EXPECT_FALSE(scenes::team_family_from_string("nope"));
}

// A small subset of families (a) and (e) with 3 vehicles (the benchmark runs hundreds,
// bench/team_scenes_main.cpp): solved answers pass the dense check; others name their stage.
TEST(TeamScenes, SubsetSolvedOrNamed) {
  int solved = 0, total = 0;
  for (TeamFamily f : {TeamFamily::Cylinders, TeamFamily::Free})
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      auto g = scenes::generate_team_scene(f, seed, 3);
      g.scenario.team_planner.samples = 5000;
      const auto r = plan_team(g.scenario);
      ++total;
      if (r.ok()) {
        ++solved;
        EXPECT_TRUE(r.check.ok()) << g.scenario.name;
        const auto* pm = r.result.metrics_as<TeamPlanMetrics>();
        EXPECT_TRUE(pm && pm->check && pm->check->passed);
        EXPECT_NEAR((r.result.trajectory.load_position.back() - g.scenario.goal_load).norm(), 0.0, 1e-6);
      } else {
        EXPECT_FALSE(r.failed_stage.empty()) << g.scenario.name;
        EXPECT_FALSE(r.result.message.empty());
      }
    }
  // a floor, not the target: the rates are measured by the benchmark (docs/team_benchmark.md)
  EXPECT_GE(solved, 7) << solved << "/" << total;
}

// The elastic copy of Problem 3 agrees with the real solve: it relaxes nothing where Problem 3
// is feasible, and where it is infeasible it relaxes a named family in a named segment.
TEST(TeamScenes, ElasticDiagnosisAgreesWithTheSolve) {
  {  // feasible
    auto g = scenes::generate_team_scene(TeamFamily::Cylinders, 1, 3);
    TeamPlanSettings s;
    s.tension.always_diagnose = true;
    const auto r = plan_team(g.scenario, s);
    ASSERT_TRUE(r.tension.ok()) << r.result.message;
    ASSERT_TRUE(r.tension.diagnosis.solved);
    EXPECT_LT(r.tension.diagnosis.total_slack, s.tension.elastic_tolerance);
  }
  {  // a window narrower than the team can pass: infeasible, the diagnosis names where
    auto g = scenes::generate_team_scene(TeamFamily::Window, 3, 6);
    TeamPlanSettings s;
    s.team_room = false;
    const auto r = plan_team(g.scenario, s);
    ASSERT_FALSE(r.ok());
    if (r.failed_stage == "tension_socp") {
      ASSERT_TRUE(r.tension.diagnosis.solved) << r.result.message;
      EXPECT_GT(r.tension.diagnosis.total_slack, s.tension.elastic_tolerance);
      EXPECT_GE(r.tension.diagnosis.segment, 0);
      EXPECT_FALSE(r.tension.diagnosis.family.empty());
      EXPECT_NE(r.result.message.find("segment"), std::string::npos) << r.result.message;
      EXPECT_TRUE(r.result.extras.elastic_diagnosis.has_value());
    } else {
      EXPECT_NE(r.result.message.find("segment"), std::string::npos) << r.failed_stage << ": " << r.result.message;
    }
  }
}

// Failure cause found on family (a) with 5 vehicles: when Algorithm 5 finds no feasible sample,
// its sampling centres leave all of the load's inertia to T_1 (the vehicle whose tension follows
// from the load equation), whose direction then swings into its neighbours' relative sectors;
// Problem 3 linearized there is infeasible. Linearized around the formation carried rigidly along
// the load it solves (and passes the dense check).
TEST(TeamScenes, RigidFormationReferenceWhenNoSampleIsFeasible) {
  const auto g = scenes::generate_team_scene(TeamFamily::Cylinders, 4);
  ASSERT_EQ(g.vehicles, 5);
  TeamPlanSettings off;
  off.tension.rigid_reference = false;
  off.fallback_cruise_factor = 0.0;  // the slower load would rescue it too: this cause alone
  off.room_level_passes = 0;         // so would sequential passes on the room levels
  const auto a = plan_team(g.scenario, off);
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  const auto b = plan_team(g.scenario);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_FALSE(b.tension.initial_feasible);
  EXPECT_TRUE(b.check.ok());
}

// Failure cause found on family (e): the world's ceiling lies outside the occupancy grid, so the
// load map's column rule did not see it and the load flew where the vehicles above it had no
// sector ("obstacle directly above the load" in an empty world). The load now stays a column
// below the ceiling.
TEST(TeamScenes, CeilingLeavesRoomAboveTheLoad) {
  const auto g = scenes::generate_team_scene(TeamFamily::Free, 3);
  ASSERT_TRUE(g.scenario.obstacles.empty());
  const auto r = plan_team(g.scenario);
  ASSERT_TRUE(r.ok()) << r.result.message;
  double zmax = -1e9;
  for (const auto& p : r.result.trajectory.load_position) zmax = std::max(zmax, p.z());
  const auto& sc = g.scenario;
  EXPECT_LE(zmax, sc.world.upper.z() - sc.cable.length - sc.vehicle.radius);
  double vmax = -1e9;
  for (const auto& v : r.result.trajectory.vehicles)
    for (const auto& p : v.position) vmax = std::max(vmax, p.z());
  EXPECT_LE(vmax + sc.vehicle.radius, sc.world.upper.z());
}

// Failure cause found on family (a), room for the team: the load path on the map inflated by the
// formation's footprint runs through a diagonal passage, where axis-aligned corridors of
// consecutive segments do not overlap (segments 8-10 of cylinders seed 18) and Problem 2 is
// infeasible. Polytope corridors (tried when the boxes fail) follow the passage.
TEST(TeamScenes, PolytopeCorridorsFollowADiagonalPassage) {
  const auto g = scenes::generate_team_scene(TeamFamily::Cylinders, 18);
  ASSERT_EQ(g.vehicles, 4);
  const Scenario& sc = g.scenario;
  const TeamPlanSettings ts;
  LoadPlannerSettings ls = ts.load;
  ls.column_height = sc.cable.length + sc.vehicle.radius + ts.tension.clearance_margin;  // as plan_team
  const OccupancyGrid room = team_room_map(sc, load_map(sc, ls), 0.56);
  ls.polytope_corridors = false;
  const auto boxes = plan_load_trajectory(sc, room, ls);
  EXPECT_EQ(boxes.failed_stage, LoadStage::LoadQpInfeasible) << boxes.message;
  ls.polytope_corridors = true;
  const auto poly = plan_load_trajectory(sc, room, ls);
  ASSERT_TRUE(poly.ok()) << poly.message;
  EXPECT_TRUE(poly.polytope_corridors);
  // every control point in its corridor, and the curve clear of the obstacles by the load's radius
  for (int k = 0; k < poly.trajectory.segments(); ++k) {
    const Eigen::MatrixXd cp = poly.trajectory.segment_control_points(k);
    for (int j = 0; j < cp.rows(); ++j) EXPECT_TRUE(poly.corridors[k].contains(cp.row(j).transpose(), 1e-6));
  }
  for (double t = 0; t <= poly.trajectory.duration(); t += 0.01)
    for (const auto& ob : sc.obstacles)
      EXPECT_GE(geometry::signed_distance(ob, poly.trajectory.evaluate3(t)), sc.load.radius) << t;
}

// Failure cause found on family (c), six vehicles: the formation's elevation is 4 deg above
// beta_min, so the team cannot tilt with the load's acceleration, and the rigid formation leaves
// the sectors; Algorithm 5's centres leave the inertia to T_1. Linearized around the formation
// with fixed directions and shared magnitudes, Problem 3 solves.
TEST(TeamScenes, FixedDirectionReferenceSharesTheInertia) {
  const auto g = scenes::generate_team_scene(TeamFamily::Six, 1);
  ASSERT_EQ(g.vehicles, 6);
  TeamPlanSettings off;
  off.tension.fixed_direction_reference = false;
  off.fallback_cruise_factor = 0.0;  // the slower load would rescue it too: this cause alone
  off.room_level_passes = 0;         // so would sequential passes on the room levels
  const auto a = plan_team(g.scenario, off);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  const auto b = plan_team(g.scenario);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_FALSE(b.tension.initial_feasible);
  EXPECT_TRUE(b.check.ok());
}

// Failure cause found on family (f): a 1.04 m window for four vehicles, narrower than their
// regular formation (0.85 m across plus the vehicles) with the sectors' margins; no formation
// reference of Problem 3 could leave the regular shape (window seed 19: the elastic copy blamed
// vehicle 4's safe flight sector at the window). The formation stretched along the load's
// velocity and narrowed across it is the next reference; the team then crosses narrower.
TEST(TeamScenes, StretchedFormationReferencePassesANarrowWindow) {
  const auto g = scenes::generate_team_scene(TeamFamily::Window, 19);
  ASSERT_EQ(g.vehicles, 4);
  TeamPlanSettings off;  // neither the stretched references nor the free cones and the file
  off.tension.stretch_factors.clear();
  off.tension.free_cones = false;
  off.tension.file_reference = false;
  off.tension.sequential_passes = 1;
  off.room_level_passes = 0;
  const auto a = plan_team(g.scenario, off);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  const auto b = plan_team(g.scenario);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  // while the load is in the window (x in [0, t]), the vehicles' spread across the travel
  // direction (y) is below that at the start
  const Trajectory& tr = b.result.trajectory;
  const double wall_x1 = g.scenario.obstacles.front().max.x();
  auto spread = [&](std::size_t k) {
    double lo = 1e9, hi = -1e9;
    for (const auto& v : tr.vehicles) {
      lo = std::min(lo, v.position[k].y());
      hi = std::max(hi, v.position[k].y());
    }
    return hi - lo;
  };
  double in_window = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (tr.load_position[k].x() >= 0.0 && tr.load_position[k].x() <= wall_x1) in_window = std::max(in_window, spread(k));
  EXPECT_GT(in_window, 0.0);
  EXPECT_LT(in_window, spread(0) - 0.1) << "start " << spread(0);
}

// Failure cause found on family (f), three vehicles: a 1.11 m window (window seed 8), narrower
// than the shrunk triangle with the sectors' margins. The elastic copy blamed a vehicle's safe
// flight sector at the window for every reference: the star-shaped sector's 45 deg wedges cannot
// represent the thin band of free directions a slot leaves, and no reference left the regular
// shape far enough. Now a free cone is grown around each vehicle's reference direction from the
// obstacle caps, the team in file is the last reference, and the sequential passes re-linearize
// around the elastic solution; the team crosses the window one behind the other.
TEST(TeamScenes, FreeConesAndAFileCrossANarrowWindow) {
  const auto g = scenes::generate_team_scene(TeamFamily::Window, 8);
  ASSERT_EQ(g.vehicles, 3);
  TeamPlanSettings off;
  off.tension.free_cones = false;
  off.tension.file_reference = false;
  const auto a = plan_team(g.scenario, off);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  EXPECT_NE(a.result.message.find("safe flight sector"), std::string::npos) << a.result.message;
  const auto b = plan_team(g.scenario);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  const Trajectory& tr = b.result.trajectory;
  const double wall_x1 = g.scenario.obstacles.front().max.x();
  double widest = 0.0;  // the team's spread across the travel direction while the load is in the window
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.load_position[k].x() < 0.0 || tr.load_position[k].x() > wall_x1) continue;
    double lo = 1e9, hi = -1e9;
    for (const auto& v : tr.vehicles) {
      lo = std::min(lo, v.position[k].y());
      hi = std::max(hi, v.position[k].y());
    }
    widest = std::max(widest, hi - lo);
  }
  // the shrunk regular triangle spans 0.62 m across; the window leaves the centres 0.51 m
  EXPECT_GT(widest, 0.0);
  EXPECT_LT(widest, 0.5);
}

// Failure cause found on family (b): the world's side walls lie outside the occupancy grid, so
// the load map did not inflate them; at a room level the load flew 0.4 m from a wall, where even
// the narrowest sector hit it ("obstacle directly above the load", cylinders_tight seed 4). The
// load map now blocks the walls' inflation like the floor's.
TEST(TeamScenes, SideWallsAreInflatedLikeObstacles) {
  const auto g = scenes::generate_team_scene(TeamFamily::CylindersTight, 4);
  const Scenario& sc = g.scenario;
  const TeamPlanSettings ts;
  const OccupancyGrid map = load_map(sc, ts.load);
  const double inflation = sc.load.radius + ts.load.inflation_margin;
  for (double y : {sc.world.lower.y() + 0.5 * inflation, sc.world.upper.y() - 0.5 * inflation})
    EXPECT_TRUE(map.occupied(Vec3(6.0, y, 1.0))) << y;
  EXPECT_FALSE(map.occupied(Vec3(6.0, sc.world.lower.y() + inflation + 0.2, 1.0)));
  const auto r = plan_team(sc);
  ASSERT_TRUE(r.ok()) << r.result.message;
  for (const auto& p : r.result.trajectory.load_position) {
    EXPECT_GE(p.y() - sc.world.lower.y(), inflation - 1e-6);
    EXPECT_GE(sc.world.upper.y() - p.y(), inflation - 1e-6);
  }
}

// Found measuring the growth with the vehicle count: seven of the seed's vehicles on 1 m cables
// are at most 0.614 m apart in a regular formation at beta_min, under the 0.62 m Problem 3
// needs; the planner spent 11 s in Problem 3 before saying "infeasible". It now says so first.
TEST(TeamScenes, TooManyVehiclesForTheSeparationFailFast) {
  const auto g = scenes::generate_team_scene(TeamFamily::Free, 1, 7);
  const auto r = plan_team(g.scenario);
  EXPECT_EQ(r.failed_stage, "formation");
  EXPECT_EQ(r.result.status, Status::Infeasible);
  EXPECT_NE(r.result.message.find("vehicles.min_separation"), std::string::npos) << r.result.message;
  const auto* timing = r.result.timing_as<TeamPlanTiming>();
  ASSERT_TRUE(timing);
  EXPECT_LT(timing->total_ms, 1000.0);
}

// Failure cause found on family (c): at the tension degree 7 the six cables' histories solved
// Problem 3 at full room only by swinging a vehicle past its tilt limit (53 deg at t = 0.16 s,
// six seed 43 then, seed 12 since the A* paths without corner cutting (49.6 deg at t = 13 s);
// the checker rejected it and no other room level solved; the room levels of then, 1, 0.5 and
// 0.25 of the footprint: the level at 0.75 added since solves it at degree 7 too). Five vehicles
// and more plan their tensions at degree 9.
TEST(TeamScenes, LargeTeamsPlanTensionsAtDegreeNine) {
  const auto g = scenes::generate_team_scene(TeamFamily::Six, 12);
  TeamPlanSettings nine;
  nine.room_fractions = {1.0, 0.5, 0.25};
  TeamPlanSettings seven = nine;
  seven.large_team_tension_degree = 0;
  seven.room_level_passes = 0;       // the later tries fail too, in minutes: the degree alone
  seven.fallback_cruise_factor = 0.0;
  const auto a = plan_team(g.scenario, seven);
  EXPECT_FALSE(a.ok());
  EXPECT_NE(a.result.message.find("tilt"), std::string::npos) << a.result.message;
  const auto b = plan_team(g.scenario, nine);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_EQ(b.tension.tensions[1].degree(), 9);
  EXPECT_TRUE(b.check.ok());
}

// Problem 3's linearization points are solved two at a time on two threads, the first that
// solves (in order) is taken and the other cancelled; one thread solves them one after the other.
// Six vehicles (seed 4): Algorithm 5 has no feasible sample, the fixed-direction reference comes
// first (references_first) and solves. The answer and its counters do not depend on the threads.
TEST(TeamScenes, LinearizationPointsSideBySideGiveTheSequentialAnswer) {
  auto g = scenes::generate_team_scene(TeamFamily::Six, 4);
  g.scenario.team_planner.threads = 1;
  const auto one = plan_team(g.scenario);
  g.scenario.team_planner.threads = 2;
  const auto two = plan_team(g.scenario);
  ASSERT_TRUE(one.ok()) << one.result.message;
  ASSERT_TRUE(two.ok()) << two.result.message;
  EXPECT_FALSE(two.tension.initial_feasible);
  EXPECT_EQ(one.tension.socp_passes, two.tension.socp_passes);
  EXPECT_EQ(one.tension.lazy_rounds, two.tension.lazy_rounds);
  EXPECT_NEAR(one.tension.cost, two.tension.cost, 1e-9 * std::abs(one.tension.cost));
  EXPECT_NEAR(one.load.cost, two.load.cost, 1e-9 * std::abs(one.load.cost));
  EXPECT_TRUE(two.check.ok());
}

#if defined(__SANITIZE_ADDRESS__)
#define SLUNG_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SLUNG_TEST_UNDER_ASAN 1
#endif
#endif

// Forests (docs/team_benchmark.md): on the last room level, Problem 3 infeasible with sectors per
// half segment is planned again with sectors per quarter segment (fallback_sector_pieces), which
// see less of the load's motion each. Forest seed 65 (three vehicles) fails without the second
// try and solves (dense check included) with it.
TEST(TeamScenes, FinerSectorsWhenProblem3IsInfeasible) {
#ifdef SLUNG_TEST_UNDER_ASAN
  GTEST_SKIP() << "two 5-10 s plans in Release: too slow for the sanitizer build (the Release suite runs it)";
#endif
  const auto g = scenes::generate_team_scene(TeamFamily::Forest, 65);
  ASSERT_EQ(g.scenario.team.count, 3);
  TeamPlanSettings one;
  one.room_levels = {0.0};  // the last level only: the one the fallback applies to
  one.fallback_cruise_factor = 0.0;  // this try alone
  one.fallback_sector_pieces = 0;
  const auto a = plan_team(g.scenario, one);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  one.fallback_sector_pieces = 4;
  const auto b = plan_team(g.scenario, one);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  EXPECT_EQ(b.tension.sectors.size(), static_cast<std::size_t>(4 * b.load.trajectory.segments()));
}

// Forests: Problem 2 infeasible on the auto time allocation (the corridors of consecutive
// segments leave the load no room to pass) is planned again with 1.5 times as many segments
// over the same duration (fallback_segment_factor). Forest seed 58 (three vehicles) fails
// without the second try and solves (dense check included) with it.
TEST(TeamScenes, MoreSegmentsWhenTheLoadQpIsInfeasible) {
  const auto g = scenes::generate_team_scene(TeamFamily::Forest, 58);
  ASSERT_EQ(g.scenario.team.count, 3);
  TeamPlanSettings s;
  s.fallback_cruise_factor = 0.0;  // this try alone
  s.fallback_segment_factor = 1.0;
  const auto a = plan_team(g.scenario, s);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "load_qp") << a.result.message;
  s.fallback_segment_factor = 1.5;
  const auto b = plan_team(g.scenario, s);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  EXPECT_EQ(b.load.segments, static_cast<int>(std::ceil(1.5 * a.load.segments - 1e-9)));
}

// Forests: Problem 3 infeasible on a room level is planned once more on the same level with the
// load at half the cruise speed (fallback_cruise_factor): each sector of a part of a segment then
// covers half the load's motion, and there are more segments. Forest seed 39 (four vehicles)
// fails on every level without the slower try and solves (dense check included) with it.
TEST(TeamScenes, SlowerLoadWhenProblem3IsInfeasible) {
#ifdef SLUNG_TEST_UNDER_ASAN
  GTEST_SKIP() << "a 10-25 s plan in Release: too slow for the sanitizer build (the Release suite runs it)";
#endif
  const auto g = scenes::generate_team_scene(TeamFamily::Forest, 39);
  ASSERT_EQ(g.scenario.team.count, 4);
  TeamPlanSettings s;
  s.fallback_cruise_factor = 0.0;
  s.room_level_passes = 0;  // they rescue this scene too (SequentialPassesOnRoomLevels)
  const auto a = plan_team(g.scenario, s);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  s.fallback_cruise_factor = 0.5;
  const auto b = plan_team(g.scenario, s);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  // the load at half speed: at least the straight distance / 0.5 m/s + the 2 s ramp, less a
  // segment of rounding (the fast tries take the A* path's length / 1 m/s + 2 s)
  const double straight = (g.scenario.goal_load - g.scenario.start_load).norm();
  EXPECT_GE(b.load.trajectory.duration(), straight / 0.5 + 2.0 - 1.0) << b.load.trajectory.duration();
}

// Forest seed 64, four vehicles: on the room levels before the last, Problem 3 is infeasible
// around Algorithm 5's initialization; without sequential passes there (and without the slower
// try) no level solves. With the default passes it solves on a room level, not on the plain
// map, after re-linearizing around the elastic solutions (docs/team_benchmark.md).
TEST(TeamScenes, SequentialPassesOnRoomLevels) {
#ifdef SLUNG_TEST_UNDER_ASAN
  GTEST_SKIP() << "a 20-40 s plan in Release: too slow for the sanitizer build (the Release suite runs it)";
#endif
  const auto g = scenes::generate_team_scene(TeamFamily::Forest, 64);
  ASSERT_EQ(g.scenario.team.count, 4);
  TeamPlanSettings s;
  s.room_level_passes = 0;
  s.fallback_cruise_factor = 0.0;
  const auto a = plan_team(g.scenario, s);
  EXPECT_FALSE(a.ok());
  EXPECT_EQ(a.failed_stage, "tension_socp") << a.result.message;
  const auto b = plan_team(g.scenario);
  ASSERT_TRUE(b.ok()) << b.result.message;
  EXPECT_TRUE(b.check.ok());
  EXPECT_GT(b.load.team_clearance, 0.0);
  EXPECT_GT(b.tension.socp_passes, 2);  // the first solve, an elastic pass, the real solve
}
