// metrics.min_clearance.per_obstacle (docs/formats.md): the named obstacles, however far, and
// those within geometry::kReportRange, on small and large scenes, in plan (check_single) and with
// the values of the exact minima over the samples (ClearanceChecker::obstacles at every sample,
// brute force).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "slung/geometry/clearance.hpp"
#include "slung/map/point_map.hpp"
#include "slung/model/first_order.hpp"
#include "slung/sim/single.hpp"

namespace slung {
namespace {

Obstacle sphere(const Vec3& c, double r, std::string name = "") {
  Obstacle o;
  o.shape = Obstacle::Shape::Ellipsoid;
  o.center = c;
  o.semi_axes = Vec3::Constant(r);
  o.name = std::move(name);
  return o;
}

// A slow pass from (-1, 0, 1) to (1, 0, 1), the vehicle swinging a little.
Trajectory pass(const Scenario& sc) {
  const model::SlungFirstOrder m = model::SlungFirstOrder::from(sc);
  std::vector<model::State> x;
  std::vector<model::Input> u;
  for (int i = 0; i <= 200; ++i) {
    model::State s = m.rest_state(Vec3(-1.0 + 0.01 * i, 0.0, 1.0));
    s.segment<3>(model::Idx::q) = sc.cable.length * Vec3(0.2 * std::sin(0.05 * i), 0.0, 1.0).normalized();
    x.push_back(s);
    u.push_back(m.hover_input());
  }
  return sim::to_trajectory(m, 0.0, 0.01, x, u);
}

// The brute-force minima per obstacle over the trajectory's samples.
std::vector<double> brute_force(const Scenario& sc, const Trajectory& tr) {
  const geometry::ClearanceChecker cc(sc);
  std::vector<double> worst(3 * sc.obstacles.size(), 1e9), per(3 * sc.obstacles.size());
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    cc.obstacles(tr.load_position[i], tr.vehicles[0].position[i], tr.vehicles[0].attitude[i], per.data());
    for (std::size_t j = 0; j < per.size(); ++j) worst[j] = std::min(worst[j], per[j]);
  }
  return worst;
}

void expect_reported(const Scenario& sc, const std::vector<std::size_t>& expected) {
  const Trajectory tr = pass(sc);
  const sim::SingleCheck chk = sim::check_single(sc, tr);
  const auto& per = chk.metrics.min_clearance.per_obstacle;
  std::vector<std::size_t> got;
  for (const auto& o : per) got.push_back(o.obstacle);
  EXPECT_EQ(got, expected);
  const auto bf = brute_force(sc, tr);
  for (const auto& o : per) {
    EXPECT_NEAR(o.vehicle, bf[3 * o.obstacle], 1e-9) << o.obstacle;
    EXPECT_NEAR(o.cable, bf[3 * o.obstacle + 1], 1e-9) << o.obstacle;
    EXPECT_NEAR(o.load, bf[3 * o.obstacle + 2], 1e-9) << o.obstacle;
    EXPECT_EQ(o.name, sc.obstacles[o.obstacle].name);
  }
}

TEST(PerObstacle, ASmallSceneReportsTheNamedOnesHoweverFarAndTheNearOnes) {
  Scenario sc;
  sc.obstacles = {sphere(Vec3(0, 1.0, 1.0), 0.3), sphere(Vec3(0, 6.0, 1.0), 0.3), sphere(Vec3(40, 0, 1.0), 0.5, "far")};
  expect_reported(sc, {0, 2});
  // The far sphere's load clearance is its distance from the nearest load position.
  const auto chk = sim::check_single(sc, pass(sc));
  ASSERT_EQ(chk.metrics.min_clearance.per_obstacle.size(), 2u);
  EXPECT_NEAR(chk.metrics.min_clearance.per_obstacle[1].load, 39.0 - 0.5 - sc.load.radius, 1e-6);
}

TEST(PerObstacle, ALargeSceneReportsTheNamedOnesAndTheNearOnes) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scenario sc;
  std::vector<std::size_t> expected;
  for (std::size_t j = 0; j < 300; ++j) {
    const bool near = j % 37 == 0, named = j % 53 == 7;
    // Near: 0.5-1.8 m beside the pass; far: 10-30 m away.
    const double d = near ? 1.0 + 0.5 * u(rng) : 20.0 + 10.0 * u(rng);
    const double a = M_PI * u(rng);
    sc.obstacles.push_back(sphere(Vec3(d * std::cos(a), d * std::sin(a), 1.0 + 0.5 * u(rng)), 0.1, named ? "named" : ""));
    if (near || named) expected.push_back(j);
  }
  // Only those truly within kReportRange count as near (the check: brute force).
  const auto bf = brute_force(sc, pass(sc));
  std::vector<std::size_t> want;
  for (std::size_t j : expected)
    if (!sc.obstacles[j].name.empty() || std::min({bf[3 * j], bf[3 * j + 1], bf[3 * j + 2]}) < geometry::kReportRange)
      want.push_back(j);
  EXPECT_GT(want.size(), 8u);
  expect_reported(sc, want);
}

// The trajectory's map minima (samples skipped by 1-Lipschitz bounds) equal the minima of
// ClearanceChecker::map at every sample, bit for bit, on random clouds near and far.
TEST(PerObstacle, TrajectoryMapMinimaEqualEverySamplesMinimum) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int cloud = 0; cloud < 6; ++cloud) {
    Scenario sc;
    std::vector<Vec3> pts;
    const double spread = 0.5 + cloud;
    for (int i = 0; i < 3000; ++i) pts.emplace_back(spread * u(rng), 1.2 + spread * u(rng), 1.5 + spread * u(rng));
    sc.point_map = std::make_shared<map::PointMap>(pts, 0.05, "random", "point_cloud");
    const Trajectory tr = pass(sc);
    const geometry::ClearanceChecker cc(sc);
    std::vector<double> worst;
    const geometry::Clearance got =
        cc.trajectory(tr.load_position, tr.vehicles[0].position, tr.vehicles[0].attitude, worst);
    geometry::Clearance want;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      const auto c = cc.map(tr.load_position[i], tr.vehicles[0].position[i], tr.vehicles[0].attitude[i]);
      want.vehicle = std::min(want.vehicle, c.vehicle);
      want.cable = std::min(want.cable, c.cable);
      want.load = std::min(want.load, c.load);
    }
    EXPECT_EQ(got.vehicle, want.vehicle) << cloud;
    EXPECT_EQ(got.cable, want.cable) << cloud;
    EXPECT_EQ(got.load, want.load) << cloud;
  }
}

}  // namespace
}  // namespace slung
