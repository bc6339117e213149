// The single planner's near set never drops an obstacle that a constraint would have seen: on
// random scenes (primitives and a map), at random states, every obstacle or map block left out
// has all its planner constraints > planner.near_active when evaluated exactly on the full set
// (brute force), and every block's box holds the balls of all its points.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "slung/geometry/shapes.hpp"
#include "slung/map/point_map.hpp"
#include "slung/model/first_order.hpp"
#include "slung/plan/near_obstacles.hpp"
#include "slung/plan/safety.hpp"

namespace slung {
namespace {


TEST(MapObstacles, EveryPointsBallLiesInAnObstacle) {
  std::mt19937_64 rng(7);
  for (int scene = 0; scene < 5; ++scene) {
    std::uniform_real_distribution<double> u(-4.0, 4.0);
    std::vector<Vec3> pts(2000);
    for (auto& p : pts) p = Vec3(u(rng), u(rng), 0.5 * u(rng));
    const double radius = 0.05 * (1 + scene % 3), block = 0.2 + 0.15 * scene;
    const map::PointMap m(pts, radius, "random", "point_cloud");
    const auto boxes = map::map_obstacles(m, block);
    EXPECT_LT(boxes.size(), pts.size());
    for (const Vec3& p : pts) {
      const bool in = std::any_of(boxes.begin(), boxes.end(),
                                  [&](const Obstacle& b) { return geometry::signed_distance(b, p) <= -radius + 1e-9; });
      EXPECT_TRUE(in) << "scene " << scene;
    }
    // Boxes are runs of one column: one block wide.
    for (const auto& b : boxes) {
      if (b.shape == Obstacle::Shape::Box) {
        EXPECT_LE((b.max - b.min).head<2>().maxCoeff(), block + 2 * radius + 1e-9);
      }
    }
  }
  // A trunk of points becomes one cylinder close around it.
  std::vector<Vec3> trunk;
  for (int k = 0; k < 60; ++k)
    for (int i = 0; i < 16; ++i) trunk.emplace_back(1 + 0.25 * std::cos(i * M_PI / 8), 2 + 0.25 * std::sin(i * M_PI / 8), 0.1 * k);
  const auto one = map::map_obstacles(map::PointMap(trunk, 0.05, "trunk", "point_cloud"), 0.4);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].shape, Obstacle::Shape::Cylinder);
  EXPECT_NEAR(one[0].radius, 0.30, 0.01);
  // A column with a gap stays two obstacles (a shelf above a passage keeps it open), narrow or wide.
  auto z_range = [](const Obstacle& b) {
    return b.shape == Obstacle::Shape::Box ? std::pair{b.min.z(), b.max.z()} : std::pair{b.z_min, b.z_max};
  };
  for (int wide = 0; wide < 2; ++wide) {
    std::vector<Vec3> shelf;
    for (int k = 0; k < 5; ++k) shelf.emplace_back(0.05, 0.05, 0.05 + 0.1 * k);  // 0..0.5 m
    for (int k = 0; k < 5; ++k) shelf.emplace_back(0.05, 0.05, 2.05 + 0.1 * k);  // 2..2.5 m
    if (wide)
      for (int i = 0; i < 30; ++i) shelf.emplace_back(0.05 + 0.1 * i, 0.05, 2.05);  // a wide board at 2 m
    const auto two = map::map_obstacles(map::PointMap(shelf, 0.05, "shelf", "point_cloud"), 0.2);
    ASSERT_GE(two.size(), 2u);
    for (const auto& b : two) {
      const auto [lo, hi] = z_range(b);
      EXPECT_TRUE(hi < 0.6 || lo > 1.9) << "wide " << wide << ": [" << lo << ", " << hi << "]";
    }
  }
}

Scenario base_scene() {
  Scenario sc;
  sc.start_load = Vec3(-6, 0, 1.3);
  sc.goal_load = Vec3(6, 0, 1.3);
  sc.vehicle.thrust_max = 2 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  return sc;
}

// Random states around the scene: load anywhere, cable up to 60 deg from the vertical, tilts.
std::vector<model::State> random_states(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<model::State> xs;
  for (int i = 0; i < n; ++i) {
    model::State x = model::State::Zero();
    x.segment<3>(model::Idx::xL) = Vec3(6 * u(rng), 3 * u(rng), 1.5 + u(rng));
    const double th = 1.0 * std::abs(u(rng)), ph = M_PI * u(rng);
    x.segment<3>(model::Idx::q) = 1.2 * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    x(model::kNx - 2) = 0.5 * u(rng);
    x(model::kNx - 1) = 0.5 * u(rng);
    xs.push_back(x);
  }
  return xs;
}

// Every left-out obstacle of `full` (the ones whose index is not in `kept`) has c > near_active.
void expect_left_out_inactive(const Scenario& full, const std::vector<char>& kept, const std::vector<model::State>& xs) {
  plan::SafetyModel s(full, full.planner);
  std::vector<double> c(s.num_state());
  int checked = 0, near_kept = 0;
  for (const auto& x : xs) {
    s.state_constraints(x, c.data(), nullptr);  // exact values of every pair (no multipliers: no skip)
    for (std::size_t o = 0; o < full.obstacles.size(); ++o)
      for (int b = 0; b < 3; ++b) {
        const double v = c[3 * o + b];
        if (!kept[o]) {
          ++checked;
          EXPECT_GT(v, full.planner.near_active) << "obstacle " << o << " body " << b << " was left out at c = " << v;
        } else if (v <= full.planner.near_active) {
          ++near_kept;
        }
      }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(near_kept, 0);  // the scenes do have active pairs (kept)
}

TEST(NearObstacles, NeverLeavesOutAPrimitiveAConstraintSees) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int scene = 0; scene < 6; ++scene) {
    Scenario sc = base_scene();
    sc.planner.minkowski = scene % 2 ? MinkowskiMethod::TraceMin : MinkowskiMethod::Directional;
    for (int i = 0; i < 60; ++i) {
      Obstacle ob;
      const Vec3 c(7 * u(rng), 4 * u(rng), 1.5 + 1.5 * u(rng));
      switch (i % 3) {
        case 0:
          ob.shape = Obstacle::Shape::Ellipsoid;
          ob.center = c;
          ob.semi_axes = Vec3(0.05 + 0.6 * std::abs(u(rng)), 0.05 + 0.6 * std::abs(u(rng)), 0.05 + 0.6 * std::abs(u(rng)));
          ob.yaw = M_PI * u(rng);
          break;
        case 1:
          ob.shape = Obstacle::Shape::Box;
          ob.min = c - Vec3(0.05 + 0.5 * std::abs(u(rng)), 0.05 + 0.5 * std::abs(u(rng)), 0.05 + std::abs(u(rng)));
          ob.max = c + Vec3(0.05 + 0.5 * std::abs(u(rng)), 0.05 + 0.5 * std::abs(u(rng)), 0.05);
          break;
        default:
          ob.shape = Obstacle::Shape::Cylinder;
          ob.center = c;
          ob.radius = 0.05 + 0.4 * std::abs(u(rng));
          if (scene % 3 == 0) ob.z_min = 0.0, ob.z_max = 1.0 + 2 * std::abs(u(rng));
      }
      sc.obstacles.push_back(ob);
    }
    const auto xs = random_states(rng, 60);
    plan::NearObstacles near(sc);
    for (const auto& x : xs) near.gather(x);
    // Which primitives were kept: the planning scenario keeps them in order.
    const Scenario ps = near.planning_scenario();
    std::vector<char> kept(sc.obstacles.size(), 0);
    std::size_t j = 0;
    for (std::size_t o = 0; o < sc.obstacles.size() && j < ps.obstacles.size(); ++o)
      if (ps.obstacles[j].center == sc.obstacles[o].center && ps.obstacles[j].min == sc.obstacles[o].min) kept[o] = 1, ++j;
    EXPECT_EQ(j, ps.obstacles.size());
    EXPECT_LT(ps.obstacles.size(), sc.obstacles.size());  // the culling does cull
    SCOPED_TRACE(::testing::Message() << "scene " << scene);
    expect_left_out_inactive(sc, kept, xs);
    // A deliberately unsound variant (gathering only pairs already in collision, c <= -0.5) must
    // leave out pairs that the constraints see: the check above can fail.
    plan::NearObstacles strict(sc);
    for (const auto& x : xs) strict.gather(x, -0.5);
    plan::SafetyModel full(sc, sc.planner);
    std::vector<double> c(full.num_state());
    const Scenario ss = strict.planning_scenario();
    int missed = 0;
    for (const auto& x : xs) {
      full.state_constraints(x, c.data(), nullptr);
      for (std::size_t o = 0; o < sc.obstacles.size(); ++o) {
        const bool in = std::any_of(ss.obstacles.begin(), ss.obstacles.end(), [&](const Obstacle& b) {
          return b.center == sc.obstacles[o].center && b.min == sc.obstacles[o].min;
        });
        for (int b = 0; b < 3; ++b) missed += !in && c[3 * o + b] <= sc.planner.near_active;
      }
    }
    EXPECT_GT(missed, 0);
  }
}

TEST(NearObstacles, NeverLeavesOutAMapBoxAConstraintSees) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int scene = 0; scene < 3; ++scene) {
    Scenario sc = base_scene();
    sc.map.block_size = 0.3 + 0.2 * scene;
    std::vector<Vec3> pts;
    for (int t = 0; t < 25; ++t) {  // trunks of points
      const Vec3 c(7 * u(rng), 4 * u(rng), 0.0);
      const double r = 0.1 + 0.2 * std::abs(u(rng));
      for (int k = 0; k < 30; ++k)
        for (int i = 0; i < 12; ++i)
          pts.push_back(c + Vec3(r * std::cos(i * M_PI / 6), r * std::sin(i * M_PI / 6), 0.1 * k));
    }
    sc.point_map = std::make_shared<map::PointMap>(pts, 0.05, "trunks", "point_cloud");
    const auto xs = random_states(rng, 60);
    plan::NearObstacles near(sc);
    for (const auto& x : xs) near.gather(x);
    // Brute force: every box of the map; kept = the ones the near set gathered.
    Scenario full = base_scene();
    full.obstacles = map::map_obstacles(*sc.point_map, sc.map.block_size);
    const Scenario ps = near.planning_scenario();
    std::vector<char> kept(full.obstacles.size(), 0);
    for (std::size_t o = 0; o < full.obstacles.size(); ++o)
      for (const auto& b : ps.obstacles)
        if (b.min == full.obstacles[o].min && b.max == full.obstacles[o].max && b.center == full.obstacles[o].center &&
            b.radius == full.obstacles[o].radius && b.z_min == full.obstacles[o].z_min)
          kept[o] = 1;
    EXPECT_EQ(static_cast<std::size_t>(std::count(kept.begin(), kept.end(), 1)), ps.obstacles.size());
    EXPECT_LT(ps.obstacles.size(), full.obstacles.size());
    SCOPED_TRACE(::testing::Message() << "scene " << scene);
    expect_left_out_inactive(full, kept, xs);
  }
}

}  // namespace
}  // namespace slung
