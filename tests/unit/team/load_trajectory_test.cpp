// Load trajectory (seed Section 3.2, Problem 2) checked independently of the planner's own
// constraint construction: control points vs corridors, Bernstein derivative bounds, boundary
// conditions, dense evaluation against the true obstacle geometry, failure stages.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "slung/core/error.hpp"
#include "slung/core/parallel.hpp"
#include "slung/core/random.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/team/load_trajectory.hpp"

using namespace slung;
using namespace slung::team;

namespace {

Scenario team_scenario(int vehicles = 3) {
  Scenario sc;
  sc.system = SystemKind::Team;
  sc.team.count = vehicles;
  sc.load.mass = 0.976;
  sc.load.radius = 0.1;
  sc.cable.length = 1.2;
  sc.world.has_bounds = true;
  sc.world.lower = Vec3(-1.5, -2.5, 0);
  sc.world.upper = Vec3(7.5, 2.5, 3);
  sc.start_load = Vec3(0, 0, 1);
  sc.goal_load = Vec3(6, 0, 1);
  auto cyl = [&](double x, double y, double r) {
    Obstacle o;
    o.shape = Obstacle::Shape::Cylinder;
    o.center = Vec3(x, y, 0);
    o.radius = r;
    sc.obstacles.push_back(o);
  };
  cyl(2.0, 0.2, 0.5);
  cyl(4.0, -0.9, 0.4);
  cyl(4.2, 1.1, 0.4);
  sc.team_planner.samples = 2000;
  sc.team_planner.segments = 15;  // the seed's Table 4.3 (the default is auto)
  sc.team_planner.segment_duration = 1.0;
  sc.team_planner.seed = 7;
  return sc;
}

void check_solution(const Scenario& sc, const LoadTrajectoryResult& r, const LoadPlannerSettings& s) {
  ASSERT_EQ(r.status, Status::Solved) << to_string(r.failed_stage) << ": " << r.message;
  const auto& p = r.trajectory;
  const int d = p.degree();
  const double T = sc.team_planner.segment_duration;
  ASSERT_EQ(static_cast<int>(r.corridors.size()), p.segments());
  const double ratio = r.bounds.delta_max / r.bounds.accel_max;
  const auto acc = p.derivative(2);
  const auto clearance_curve = [&](int k) {  // control points of x + (delta/a) x'' at degree d
    return Eigen::MatrixXd(p.segment_control_points(k) + ratio * acc.elevate(2).segment_control_points(k));
  };
  for (int k = 0; k < p.segments(); ++k) {
    const Corridor& c = r.corridors[static_cast<std::size_t>(k)];
    const Eigen::MatrixXd cp = p.segment_control_points(k);
    for (int j = 0; j <= d; ++j) EXPECT_TRUE(c.contains(cp.row(j).transpose(), 1e-6)) << "segment " << k;
    const Eigen::MatrixXd ac = acc.segment_control_points(k);
    EXPECT_LE(ac.leftCols(2).cwiseAbs().maxCoeff(), r.bounds.accel_max * (1 + 1e-6));
    const Eigen::MatrixXd cl = clearance_curve(k);
    for (int j = 0; j <= d; ++j)  // (3.19): horizontally offset, vertically as is
      EXPECT_TRUE(c.contains(Vec3(cl(j, 0), cl(j, 1), cp(j, 2)), 1e-6)) << "segment " << k << " point " << j;
  }
  // Boundary conditions (3.13): at rest at start and goal.
  EXPECT_LT((p.evaluate3(0.0) - sc.start_load).norm(), 1e-6);
  EXPECT_LT((p.evaluate3(p.duration()) - sc.goal_load).norm(), 1e-6);
  for (int eta = 1; eta <= s.boundary_order; ++eta) {
    EXPECT_LT(p.evaluate3(0.0, eta).norm(), 1e-5 * std::pow(10.0, eta)) << eta;
    EXPECT_LT(p.evaluate3(p.duration(), eta).norm(), 1e-5 * std::pow(10.0, eta)) << eta;
  }
  // Continuity (3.14) at the joints up to order 5 (left and right limits). The equality rows hold
  // to the QP's tolerance on the control points; the derivative's factor d!/(d - eta)! carries that
  // into orders 4 and 5 ten times larger (measured 1.4e-4 relative at order 5 on an AMD AVX2 build,
  // under 1e-4 on the recording machine); a missing continuity row would leave O(1) jumps.
  for (int k = 1; k < p.segments(); ++k)
    for (int eta = 0; eta <= 5; ++eta) {
      const Vec3 left = p.evaluate3(k * T - 1e-9, eta), right = p.evaluate3(k * T + 1e-9, eta);
      const double tol = (eta >= 4 ? 1e-3 : 1e-4) * (1.0 + left.norm());
      EXPECT_LT((left - right).norm(), tol) << "joint " << k << " eta " << eta;
    }
  // Dense evaluation against the TRUE geometry: load sphere clear of every obstacle and floor.
  for (double t = 0.0; t <= p.duration(); t += 0.01) {
    const Vec3 x = p.evaluate3(t);
    EXPECT_GE(x.z() - sc.world.lower.z(), sc.load.radius) << "t=" << t;
    for (const auto& ob : sc.obstacles) EXPECT_GE(geometry::signed_distance(ob, x), sc.load.radius) << "t=" << t;
    EXPECT_TRUE((x.array() >= sc.world.lower.array()).all() && (x.array() <= sc.world.upper.array()).all());
  }
}

}  // namespace

TEST(LoadBounds, ThreeVehicleClosedFormsOfTheSeed) {
  const double m = 0.976, g = 9.81, l = 1.2, dI = 0.6, bmin = 0.7;
  const TeamBounds b = team_bounds(3, m, g, l, dI, bmin);
  const double bmax = std::acos(dI / (std::sqrt(3.0) * l));
  EXPECT_NEAR(b.beta_max, bmax, 1e-12);
  EXPECT_NEAR(b.tension_min, m * g / (3 * std::sin(bmax)), 1e-12);
  EXPECT_NEAR(b.tension_max, m * g / (3 * std::sin(bmin)), 1e-12);
  EXPECT_NEAR(b.delta_max, l * std::cos(bmin), 1e-12);
  EXPECT_NEAR(b.accel_max,
              (2 * b.tension_max * std::cos(bmin) * std::cos(b.theta_collision / 2) - b.tension_min * std::cos(bmax)) / m,
              1e-12);
}

TEST(LoadBounds, ForceBalanceOfTheExtremeFormationForNVehicles) {
  // Build the Fig. 3.3(b) formation explicitly and check: vertical force = m_L g, leading
  // vehicles delta_I apart, horizontal force / m_L = a_max.
  for (int n : {2, 3, 4, 5}) {
    const double m = 0.976, g = 9.81, l = 1.2, dI = 0.6;
    const TeamBounds b = team_bounds(n, m, g, l, dI);
    Vec3 F = Vec3::Zero();
    std::vector<Vec3> pos;
    for (int i = 0; i < n - 1; ++i) {
      const double phi = (i - 0.5 * (n - 2)) * b.theta_collision;
      const Vec3 q(std::cos(b.beta_min) * std::cos(phi), std::cos(b.beta_min) * std::sin(phi), std::sin(b.beta_min));
      F += b.tension_max * q;
      pos.push_back(l * q);
    }
    const Vec3 qt(-std::cos(b.beta_max), 0, std::sin(b.beta_max));
    F += b.tension_min * qt;
    EXPECT_NEAR(F.z(), m * g, 1e-9) << n;
    EXPECT_NEAR(F.y(), 0.0, 1e-9) << n;
    EXPECT_NEAR(F.x() / m, b.accel_max, 1e-9) << n;
    for (std::size_t i = 1; i < pos.size(); ++i) EXPECT_NEAR((pos[i] - pos[i - 1]).norm(), dI, 1e-9);
    // Hover formation: regular n-gon of side delta_I at elevation beta_max.
    EXPECT_NEAR(2 * b.hover_radius * std::sin(M_PI / n), dI, 1e-12);
    EXPECT_NEAR(l * std::cos(b.beta_max), b.hover_radius, 1e-12);
  }
}

TEST(LoadBounds, BadInputNamesField) {
  try {
    team_bounds(6, 1.0, 9.81, 0.5, 0.6);  // hexagon of side 0.6 needs radius 0.6 > l
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "vehicles.min_separation");
  }
  try {  // 8 seed vehicles 0.6 m apart on 1 m cables: the formation cannot stay above 45 deg
    team_bounds(8, 0.976, 9.81, 1.0, 0.6);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "vehicles.count");
    EXPECT_NE(std::string(e.what()).find("fewer vehicles"), std::string::npos) << e.what();
  }
  EXPECT_THROW(team_bounds(1, 1.0, 9.81, 1.2, 0.6), InvalidInput);
  EXPECT_THROW(team_bounds(3, 1.0, 9.81, 1.2, 0.6, 1.5), InvalidInput);
}

TEST(LoadTrajectory, SolvesClutteredScenario) {
  const Scenario sc = team_scenario();
  const LoadPlannerSettings s;
  const LoadTrajectoryResult r = plan_load_trajectory(sc, s);
  check_solution(sc, r, s);
  EXPECT_GT(r.feasible_samples, 0);
  EXPECT_LE(r.feasible_samples, r.samples);
  EXPECT_EQ(r.samples, 2000);
  EXPECT_EQ(r.joints.size(), 16u);
  EXPECT_LE(r.cost, r.best_sample_cost * (1 + 1e-6));  // the QP improves on the sample
  EXPECT_EQ(r.failed_stage, LoadStage::None);
}

TEST(LoadTrajectory, FourAndFiveVehicles) {
  for (int n : {4, 5}) {
    const Scenario sc = team_scenario(n);
    const LoadPlannerSettings s;
    const LoadTrajectoryResult r = plan_load_trajectory(sc, s);
    EXPECT_EQ(r.bounds.vehicles, n);
    check_solution(sc, r, s);
  }
}

TEST(LoadTrajectory, ReproducibleAcrossThreadCounts) {
  Scenario sc = team_scenario();
  sc.team_planner.threads = 1;
  const auto a = plan_load_trajectory(sc);
  sc.team_planner.threads = 2;
  const auto b = plan_load_trajectory(sc);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.feasible_samples, b.feasible_samples);
  EXPECT_EQ(a.best_sample_cost, b.best_sample_cost);
  EXPECT_LT((a.trajectory.control_points() - b.trajectory.control_points()).norm(), 1e-9);
}

TEST(LoadTrajectory, OneQpPerAxisHasTheOptimumOfTheCoupledQp) {
  // Box corridors do not couple the axes: three QPs (the default) and one give the same optimum.
  for (int vehicles : {3, 4}) {
    const Scenario sc = team_scenario(vehicles);
    LoadPlannerSettings s;
    const auto split = plan_load_trajectory(sc, s);
    s.split_axes = false;
    const auto joint = plan_load_trajectory(sc, s);
    ASSERT_TRUE(split.ok() && joint.ok()) << split.message << " / " << joint.message;
    ASSERT_FALSE(split.polytope_corridors);
    check_solution(sc, split, LoadPlannerSettings{});
    EXPECT_NEAR(split.cost, joint.cost, 1e-3 * joint.cost) << vehicles;
    EXPECT_LT((split.trajectory.control_points() - joint.trajectory.control_points()).cwiseAbs().maxCoeff(), 1e-3)
        << vehicles;
  }
}

// slung::parallel_for (core, used here for the per-axis QPs): an exception in a worker reaches
// the caller, the one of the lowest index, on one thread and on two.
TEST(LoadTrajectory, ParallelForPassesExceptionsOn) {
  for (int threads : {1, 2}) {
    std::vector<int> done(64, 0);
    try {
      slung::parallel_for(64, threads, [&](int i) {
        if (i == 5 || i == 40) throw std::runtime_error(std::to_string(i));
        done[static_cast<std::size_t>(i)] = 1;
      });
      ADD_FAILURE() << "no exception, threads " << threads;
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "5") << threads;
    }
    EXPECT_EQ(done[0], 1) << threads;
  }
}

TEST(LoadTrajectory, GoalWalledOffGivesAStarNoPath) {
  Scenario sc = team_scenario();
  Obstacle wall;
  wall.shape = Obstacle::Shape::Box;
  wall.min = Vec3(5.0, -3, -1);
  wall.max = Vec3(5.2, 3, 4);
  sc.obstacles.push_back(wall);
  const auto r = plan_load_trajectory(sc);
  EXPECT_EQ(r.status, Status::Infeasible);
  EXPECT_EQ(r.failed_stage, LoadStage::AStarNoPath);
  EXPECT_STREQ(to_string(r.failed_stage), "astar_no_path");
}

TEST(LoadTrajectory, NoCollisionFreeSampleGivesSamplingInfeasible) {
  // One segment: no waypoints to bend the curve, the straight rest-to-rest polynomial crosses
  // the wall while A* goes around it.
  Scenario sc = team_scenario();
  sc.obstacles.clear();
  Obstacle wall;
  wall.shape = Obstacle::Shape::Box;
  wall.min = Vec3(2.8, -1.5, -1);
  wall.max = Vec3(3.2, 1.5, 4);
  sc.obstacles.push_back(wall);
  sc.team_planner.segments = 1;
  sc.team_planner.segment_duration = 10.0;
  sc.team_planner.samples = 50;
  const auto r = plan_load_trajectory(sc);
  EXPECT_EQ(r.failed_stage, LoadStage::SamplingInfeasible) << r.message;
  EXPECT_EQ(r.feasible_samples, 0);
  EXPECT_STREQ(to_string(r.failed_stage), "sampling_infeasible");
}

TEST(LoadTrajectory, TooFastForTheAccelerationBoundGivesLoadQpInfeasible) {
  Scenario sc = team_scenario();
  sc.obstacles.clear();
  sc.team_planner.segment_duration = 0.08;  // 6 m in 1.2 s needs ~ 17 m/s^2 > a_max
  sc.team_planner.samples = 20;
  const auto r = plan_load_trajectory(sc);
  EXPECT_EQ(r.failed_stage, LoadStage::LoadQpInfeasible) << r.message;
  EXPECT_STREQ(to_string(r.failed_stage), "load_qp_infeasible");
}

TEST(LoadTrajectory, BadSettingsThrow) {
  Scenario sc = team_scenario();
  sc.team_planner.segments = -1;  // 0 is auto
  try {
    (void)plan_load_trajectory(sc);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "team_planner.segments");
  }
}

TEST(LoadTrajectory, UnboundedWorldAndNarrowPassage) {
  Scenario sc = team_scenario();
  sc.world.has_bounds = false;  // grid around start/goal, floor at z = 0
  sc.world.lower = Vec3(-1e9, -1e9, 0.0);
  sc.world.upper = Vec3(1e9, 1e9, 1e9);
  sc.obstacles.clear();
  auto box = [&](Vec3 lo, Vec3 hi) {
    Obstacle o;
    o.shape = Obstacle::Shape::Box;
    o.min = lo;
    o.max = hi;
    sc.obstacles.push_back(o);
  };
  box(Vec3(2.5, -4, 0), Vec3(3.5, -0.4, 4));  // 0.8 m gap around y = 0
  box(Vec3(2.5, 0.4, 0), Vec3(3.5, 4, 4));
  const LoadPlannerSettings s;
  const auto r = plan_load_trajectory(sc, s);
  ASSERT_EQ(r.status, Status::Solved) << to_string(r.failed_stage) << ": " << r.message;
  for (double t = 0.0; t <= r.trajectory.duration(); t += 0.01) {
    const Vec3 x = r.trajectory.evaluate3(t);
    for (const auto& ob : sc.obstacles) EXPECT_GE(geometry::signed_distance(ob, x), sc.load.radius) << "t=" << t;
    EXPECT_GE(x.z(), sc.load.radius);
  }
  // Through the gap: the passage is narrower than 2 delta_max, so the clearance constraint
  // (3.19) limits the lateral acceleration there.
  bool through_gap = false;
  for (double t = 0.0; t <= r.trajectory.duration(); t += 0.05) {
    const Vec3 x = r.trajectory.evaluate3(t);
    if (x.x() > 2.6 && x.x() < 3.4) through_gap = through_gap || std::abs(x.y()) < 0.3;
  }
  EXPECT_TRUE(through_gap);
}

// segments / segment_duration `auto` (0): the time follows the path (cruise speed plus ramps),
// one segment per second; an explicit duration with auto segments keeps the duration.
TEST(LoadTrajectory, AutoTimeAllocationFollowsThePathLength) {
  Scenario sc = team_scenario();
  sc.obstacles.clear();
  sc.team_planner.samples = 50;
  for (double dist : {2.0, 6.0, 20.0}) {
    sc.goal_load = sc.start_load + Vec3(dist, 0, 0);
    sc.world.upper.x() = std::max(sc.world.upper.x(), sc.goal_load.x() + 2.0);
    sc.team_planner.segments = 0;
    sc.team_planner.segment_duration = 0.0;
    const LoadPlannerSettings s;
    const auto r = plan_load_trajectory(sc, s);
    ASSERT_TRUE(r.ok()) << dist << ": " << r.message;
    const double expect = std::max(s.min_duration, dist / s.cruise_speed + s.ramp_time);
    // the A* path is at least the straight distance and at most a few cells longer
    EXPECT_GE(r.segments, std::max(s.min_segments, static_cast<int>(std::ceil(expect - 1e-9)))) << dist;
    EXPECT_LE(r.segments, static_cast<int>(std::ceil(expect + 0.5))) << dist;
    EXPECT_NEAR(r.segment_duration, 1.0, 1e-12);
    EXPECT_NEAR(r.trajectory.duration(), r.segments * 1.0, 1e-9);
    EXPECT_NEAR((r.trajectory.evaluate3(r.trajectory.duration()) - sc.goal_load).norm(), 0.0, 1e-6);
    sc.team_planner.segments = 5;  // explicit count, auto duration
    const auto r5 = plan_load_trajectory(sc, s);
    ASSERT_TRUE(r5.ok()) << r5.message;
    EXPECT_EQ(r5.segments, 5);
    EXPECT_GE(r5.trajectory.duration(), expect - 1e-9);
  }
}

// Polytope corridors on seeded random grids: the chord is inside, and no point of the polytope
// (dense random points, checked on the grid itself) lies in an occupied cell.
TEST(PolytopeCorridor, ContainsTheChordAndNoOccupiedPoint) {
  int built = 0, cases = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Random rng(seed, 11);
    OccupancyGrid g(Vec3(0, 0, 0), Vec3(4, 4, 2), 0.1);
    for (int o = 0; o < 6; ++o) {  // random blobs
      const Vec3 c(rng.uniform(0, 4), rng.uniform(0, 4), rng.uniform(0, 2));
      const double r = rng.uniform(0.1, 0.6);
      for (int z = 0; z < g.nz(); ++z)
        for (int y = 0; y < g.ny(); ++y)
          for (int x = 0; x < g.nx(); ++x)
            if ((g.center_of(Index3(x, y, z)) - c).norm() < r) g.set_occupied(Index3(x, y, z));
    }
    Vec3 p0, p1;
    int tries = 0;
    do {
      p0 = Vec3(rng.uniform(0.2, 3.8), rng.uniform(0.2, 3.8), rng.uniform(0.2, 1.8));
      p1 = p0 + Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3));
    } while ((g.occupied(p0) || g.occupied(p1)) && ++tries < 100);
    if (g.occupied(p0) || g.occupied(p1)) continue;
    ++cases;
    Corridor c;
    if (!polytope_corridor(g, p0, p1, 1.5, c)) continue;
    ++built;
    EXPECT_TRUE(c.polytope() || c.normals.empty());
    for (int q = 0; q <= 50; ++q) EXPECT_TRUE(c.contains(p0 + (p1 - p0) * (q / 50.0), 1e-9)) << seed;
    int inside = 0;
    for (int q = 0; q < 20000; ++q) {
      const Vec3 x(rng.uniform(c.lower.x(), c.upper.x()), rng.uniform(c.lower.y(), c.upper.y()),
                   rng.uniform(c.lower.z(), c.upper.z()));
      if (!c.contains(x)) continue;
      ++inside;
      ASSERT_FALSE(g.occupied(x)) << "seed " << seed << " point " << x.transpose();
    }
    EXPECT_GT(inside, 0);
  }
  EXPECT_GE(cases, 30);
  EXPECT_GE(built, cases * 8 / 10);  // the chord was free in most cases
}
