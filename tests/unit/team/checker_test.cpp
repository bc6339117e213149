// Dense team checker: a hovering formation passes; each kind of violation is detected.
#include <gtest/gtest.h>

#include <cmath>

#include "slung/team/checker.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::team;

namespace {

struct Fixture {
  Scenario sc;
  Trajectory tr;
  double Tmin = 3.0, Tmax = 5.0;
};

// Three vehicles hovering at 55 deg cable elevation for 1 s; tensions balance the load weight.
Fixture hover() {
  Fixture f;
  f.sc.system = SystemKind::Team;
  f.sc.vehicle.mass = 0.762;
  f.sc.vehicle.radius = 0.2;
  f.sc.vehicle.thrust_min = 0.0;
  f.sc.vehicle.thrust_max = 15.0;
  f.sc.load.mass = 0.976;
  f.sc.load.radius = 0.1;
  f.sc.cable.length = 1.0;
  f.sc.cable.radius = 0.02;
  f.sc.team.count = 3;
  f.sc.team.min_separation = 0.6;
  f.sc.world.has_bounds = true;
  f.sc.world.lower = Vec3(-3, -3, 0);
  f.sc.world.upper = Vec3(3, 3, 3);
  const double el = 55 * M_PI / 180, g = f.sc.gravity;
  const double T = f.sc.load.mass * g / (3 * std::sin(el));
  f.tr.vehicles.resize(3);
  f.tr.cables.resize(3);
  for (int s = 0; s <= 100; ++s) {
    f.tr.t.push_back(0.01 * s);
    const Vec3 xL(0, 0, 1);
    f.tr.load_position.push_back(xL);
    f.tr.load_velocity.push_back(Vec3::Zero());
    for (int i = 0; i < 3; ++i) {
      const double az = 2 * M_PI * i / 3;
      const Vec3 q(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Vec3 F = f.sc.vehicle.mass * g * Vec3::UnitZ() + T * q;
      f.tr.vehicles[i].position.push_back(xL + q);
      f.tr.vehicles[i].velocity.push_back(Vec3::Zero());
      f.tr.vehicles[i].attitude.push_back(Quat::FromTwoVectors(Vec3::UnitZ(), F.normalized()));
      f.tr.vehicles[i].thrust.push_back(F.norm());
      f.tr.cables[i].tension.push_back(T * q);
    }
  }
  return f;
}

using slung::test_support::cylinder;

}  // namespace

TEST(TeamChecker, HoverPasses) {
  auto f = hover();
  f.sc.obstacles = {cylinder(2.0, 0, 0.3)};
  const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
  EXPECT_TRUE(r.ok()) << (r.failures.empty() ? "" : r.failures[0]);
  EXPECT_EQ(r.status, Status::Solved);
  EXPECT_NEAR(r.metrics.min_separation_m.value(), std::sqrt(3.0) * std::cos(55 * M_PI / 180), 1e-9);
  EXPECT_NEAR(r.metrics.max_cable_length_error_m, 0.0, 1e-12);
}

TEST(TeamChecker, DetectsEachViolation) {
  {  // vehicle 0 (at +x, 0.57 m out, z = 1.82) inside a cylinder
    auto f = hover();
    f.sc.obstacles = {cylinder(0.75, 0, 0.1)};
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_EQ(r.status, Status::Collision);
    EXPECT_LT(r.metrics.min_clearance_vehicle_m.value(), 0.0);
  }
  {  // an obstacle that touches only cable 0 (below the vehicle, above the load)
    auto f = hover();
    Obstacle b;
    b.shape = Obstacle::Shape::Box;
    b.min = Vec3(0.25, -0.05, 1.3);
    b.max = Vec3(0.3, 0.05, 1.45);
    f.sc.obstacles = {b};
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_EQ(r.status, Status::Collision);
    EXPECT_LT(r.metrics.min_clearance_cable_m.value(), 0.0);
  }
  {  // tension above T_max
    auto f = hover();
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, 3.5);
    EXPECT_EQ(r.status, Status::Infeasible);
    ASSERT_FALSE(r.failures.empty());
    EXPECT_NE(r.failures[0].find("tension outside"), std::string::npos);
  }
  {  // tension not along the cable (slack direction)
    auto f = hover();
    f.tr.cables[1].tension[50] = -f.tr.cables[1].tension[50];
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_FALSE(r.ok());
  }
  {  // cable too long
    auto f = hover();
    f.tr.vehicles[2].position[10].z() += 0.05;
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_FALSE(r.ok());
    EXPECT_GT(r.metrics.max_cable_length_error_m, 0.01);
  }
  {  // separation
    auto f = hover();
    f.sc.team.min_separation = 1.0;
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_EQ(r.status, Status::Collision);
  }
  {  // floor and world bounds
    auto f = hover();
    f.sc.world.upper.z() = 1.9;
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_EQ(r.status, Status::Collision);
    EXPECT_LT(r.metrics.min_world_bounds_margin_m.value(), 0.0);
  }
  {  // thrust and tilt limits
    auto f = hover();
    f.sc.vehicle.thrust_max = 9.0;
    f.sc.vehicle.max_tilt = 5 * M_PI / 180;
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_EQ(r.status, Status::Infeasible);
    EXPECT_EQ(r.failures.size(), 2u);
  }
  {  // sampling too coarse
    auto f = hover();
    f.tr.t[50] += 0.02;
    const auto r = check_team_trajectory(f.sc, f.tr, f.Tmin, f.Tmax);
    EXPECT_FALSE(r.ok());
  }
}
