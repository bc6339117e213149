// Culling per stage (SafetyModel::near_obstacles, docs/maps.md): on random scenes, at random
// states, every obstacle the index leaves out has all three constraints > near_active when every
// obstacle is evaluated exactly (brute force), and a deliberately unsound variant (half the radii)
// fails that check; the culled interval certificate answers as the full one; and a plan with
// culling is bitwise the plan with every obstacle evaluated at every stage.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/plan/planner.hpp"
#include "slung/plan/safety.hpp"

namespace slung {
namespace {

using model::Idx;

// A scene of n random ellipsoids, boxes and cylinders in a 16 x 10 x 4 m room around the line
// from (-6, 0, 1.3) to (6, 0, 1.3), none within `keep_clear` of its ends.
Scenario random_scene(std::mt19937_64& rng, int n, MinkowskiMethod method, double keep_clear, double size) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scenario sc;
  sc.start_load = Vec3(-6, 0, 1.3);
  sc.goal_load = Vec3(6, 0, 1.3);
  sc.vehicle.thrust_max = 2 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  sc.planner.minkowski = method;
  while (static_cast<int>(sc.obstacles.size()) < n) {
    Obstacle ob;
    const Vec3 c(8 * u(rng), 5 * u(rng), 2.0 + 2.0 * u(rng));
    const double a = size * (0.1 + std::abs(u(rng))), b = size * (0.1 + std::abs(u(rng)));
    switch (sc.obstacles.size() % 3) {
      case 0:
        ob.shape = Obstacle::Shape::Ellipsoid;
        ob.center = c;
        ob.semi_axes = Vec3(a, b, size * (0.1 + std::abs(u(rng))));
        ob.yaw = M_PI * u(rng);
        break;
      case 1:
        ob.shape = Obstacle::Shape::Box;
        ob.min = c - Vec3(a, b, size * (0.1 + std::abs(u(rng))));
        ob.max = c + Vec3(b, a, 0.1 * size);
        break;
      default:
        ob.shape = Obstacle::Shape::Cylinder;
        ob.center = c;
        ob.radius = 0.5 * a;
        if (sc.obstacles.size() % 2) ob.z_min = 0.0, ob.z_max = c.z();
    }
    const double d = std::min(geometry::signed_distance(ob, sc.start_load), geometry::signed_distance(ob, sc.goal_load));
    const double dv = std::min(geometry::signed_distance(ob, sc.start_load + Vec3(0, 0, sc.cable.length)),
                               geometry::signed_distance(ob, sc.goal_load + Vec3(0, 0, sc.cable.length)));
    if (std::min(d, dv) > keep_clear) sc.obstacles.push_back(ob);
  }
  return sc;
}

// Random states in the room: cable up to 57 deg from the vertical, |q| up to 3 % off its length,
// tilts up to 0.5 rad, load velocities up to `speed` per axis.
model::State random_state(std::mt19937_64& rng, double speed = 3.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  model::State x = model::State::Zero();
  x.segment<3>(Idx::xL) = Vec3(8 * u(rng), 5 * u(rng), 1.8 + 1.5 * u(rng));
  const double th = std::abs(u(rng)), ph = M_PI * u(rng);
  x.segment<3>(Idx::q) =
      1.2 * (1.0 + 0.03 * u(rng)) * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  x.segment<3>(Idx::vL) = speed * Vec3(u(rng), u(rng), u(rng));
  const Vec3 w(2 * u(rng), 2 * u(rng), 2 * u(rng));
  const Vec3 qn = x.segment<3>(Idx::q).normalized();
  x.segment<3>(Idx::w) = w - w.dot(qn) * qn;
  x(model::kNx - 2) = 0.5 * u(rng);
  x(model::kNx - 1) = 0.5 * u(rng);
  return x;
}

TEST(StageCulling, NeverLeavesOutAnObstacleAConstraintSees) {
  std::mt19937_64 rng(3);
  int culled_total = 0, listed_total = 0, unsound_missed = 0;
  for (int scene = 0; scene < 6; ++scene) {
    const auto method = scene % 2 ? MinkowskiMethod::TraceMin : MinkowskiMethod::Directional;
    const Scenario sc = random_scene(rng, 300, method, 0.0, 0.3 + 0.3 * (scene % 3));
    plan::SafetyModel s(sc, sc.planner);
    s.set_stage_culling(true);
    const int n = static_cast<int>(sc.obstacles.size());
    std::vector<double> c(s.num_state()), cl(s.num_state()), lam(s.num_state(), 0.0);
    std::vector<int> ids(n), bad(n);
    std::vector<char> in(n);
    int near_pairs = 0;
    for (int t = 0; t < 400; ++t) {
      const model::State x = random_state(rng);
      s.state_constraints(x, c.data(), nullptr);  // exact values of every pair (no multipliers: no skip)
      const int m = s.near_obstacles(x, ids.data());
      std::fill(in.begin(), in.end(), 0);
      for (int k = 0; k < m; ++k) {
        ASSERT_FALSE(in[ids[k]]) << "listed twice";
        in[ids[k]] = 1;
      }
      listed_total += m;
      culled_total += n - m;
      for (int i = 0; i < n; ++i)
        for (int b = 0; b < 3; ++b) {
          if (c[3 * i + b] <= sc.planner.near_active) ++near_pairs;
          if (!in[i]) {
            ASSERT_GT(c[3 * i + b], sc.planner.near_active) << "scene " << scene << " obstacle " << i;
          }
        }
      // The listed evaluation gives the full evaluation's values (with the far-field skip: zero
      // multipliers, skip at near_active), slot by slot.
      std::vector<double> skip(s.num_state());
      s.state_constraints(x, skip.data(), nullptr, lam.data(), sc.planner.near_active);
      std::fill(cl.begin(), cl.end(), -7.0);
      s.state_constraints_of(ids.data(), m, x, nullptr, cl.data(), nullptr, nullptr, lam.data(), sc.planner.near_active);
      for (int k = 0; k < m; ++k)
        for (int b = 0; b < 3; ++b) ASSERT_EQ(cl[3 * ids[k] + b], skip[3 * ids[k] + b]);
      ASSERT_EQ(cl[3 * n], skip[3 * n]);
      ASSERT_EQ(cl[3 * n + 1], skip[3 * n + 1]);
      // Unsound: half the radii leave out pairs the constraints see.
      const int h = s.near_obstacles(x, bad.data(), 0.5);
      std::fill(in.begin(), in.end(), 0);
      for (int k = 0; k < h; ++k) in[bad[k]] = 1;
      for (int i = 0; i < n; ++i)
        for (int b = 0; b < 3; ++b) unsound_missed += !in[i] && c[3 * i + b] <= sc.planner.near_active;
    }
    EXPECT_GT(near_pairs, 50) << "scene " << scene << ": the states do come near obstacles";
  }
  EXPECT_GT(culled_total, 3 * listed_total) << "the index does cull";
  EXPECT_GT(unsound_missed, 0) << "the check above can fail";
}

// The culled interval certificate has the full one's answer; the unsound variant differs.
TEST(StageCulling, CertificateAnswersAsTheFullOne) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int certified = 0, refused = 0, unsound_differs = 0;
  for (int scene = 0; scene < 4; ++scene) {
    const auto method = scene % 2 ? MinkowskiMethod::TraceMin : MinkowskiMethod::Directional;
    // Sparser than above, and slower: the certificate needs room around the states.
    const Scenario sc = random_scene(rng, 40, method, 0.0, 0.2 + 0.1 * scene);
    plan::SafetyModel s(sc, sc.planner);
    s.set_stage_culling(true);
    std::vector<int> ids(sc.obstacles.size());
    for (int t = 0; t < 2000; ++t) {
      const model::State x = random_state(rng, 0.5 * (t % 3));
      const double f = sc.vehicle.thrust_max * u01(rng);
      double lo_full = 0.0, lo_near = 0.0, lo_bad = 0.0;
      const bool full = s.certified_clear_thrust(x, f, sc.planner.dt, lo_full);
      const bool near = s.certified_clear_near(x, f, sc.planner.dt, lo_near, ids.data());
      ASSERT_EQ(full, near) << "scene " << scene << " trial " << t;
      if (full) {
        ++certified;
        EXPECT_GT(lo_near, 0.0);
        EXPECT_GE(lo_near, lo_full);  // fewer pairs
      } else {
        ++refused;
      }
      unsound_differs += s.certified_clear_near(x, f, sc.planner.dt, lo_bad, ids.data(), 0.4) != full;
    }
  }
  EXPECT_GT(certified, 100);
  EXPECT_GT(refused, 100);
  EXPECT_GT(unsound_differs, 0) << "the check above can fail";
}

// One solve on a scene of many obstacles, some of them on the way: with culling per stage the
// iterates, and so the plan, its multipliers and penalties, are bitwise those with every obstacle
// evaluated at every stage (both models, both Minkowski methods, cold and warm).
template <class M>
void expect_same_plans(const Scenario& sc) {
  plan::BasicPlanner<M> culled(sc), full(sc);
  culled.set_time_budget(0.0);
  full.set_time_budget(0.0);
  culled.safety().set_stage_culling(true);
  full.safety().set_stage_culling(false);
  const model::State x0 = culled.model().rest_state(sc.start_load);
  const plan::Plan a = culled.plan(x0, sc.goal_load), b = full.plan(x0, sc.goal_load);
  ASSERT_TRUE(a.valid() && b.valid());
  EXPECT_EQ(a.info.iterations, b.info.iterations);
  EXPECT_EQ(a.info.status, b.info.status) << a.info.message << " / " << b.info.message;
  EXPECT_GT(a.info.iterations, 5);
  for (std::size_t k = 0; k < a.u.size(); ++k) ASSERT_EQ(a.u[k], b.u[k]) << "input " << k;
  for (std::size_t k = 0; k < a.x.size(); ++k) ASSERT_EQ(a.x[k], b.x[k]) << "state " << k;
  EXPECT_EQ(a.multipliers, b.multipliers);
  EXPECT_EQ(a.penalties, b.penalties);
  EXPECT_EQ(a.info.max_violation, b.info.max_violation);
  // The multipliers are nonzero somewhere (the obstacles on the way are active), and warm starts
  // from them (the scan of the multipliers) agree too.
  EXPECT_TRUE(std::any_of(a.multipliers.begin(), a.multipliers.end(), [](double v) { return v > 0.0; }));
  const model::State x1 = a.x[3];
  const plan::Plan aw = culled.plan(x1, sc.goal_load, 3 * sc.planner.dt, &a);
  const plan::Plan bw = full.plan(x1, sc.goal_load, 3 * sc.planner.dt, &b);
  EXPECT_EQ(aw.u, bw.u);
  EXPECT_EQ(aw.multipliers, bw.multipliers);
  // The culling does cull: few obstacles are near the planned states.
  std::vector<int> ids(sc.obstacles.size());
  std::size_t listed = 0;
  for (const auto& x : a.x) listed += static_cast<std::size_t>(culled.safety().near_obstacles(x, ids.data()));
  EXPECT_LT(listed, a.x.size() * sc.obstacles.size() / 5);
}

TEST(StageCulling, PlanEqualsThePlanOnEveryObstacle) {
  std::mt19937_64 rng(17);
  for (int scene = 0; scene < 4; ++scene) {
    SCOPED_TRACE(::testing::Message() << "scene " << scene);
    const auto method = scene % 2 ? MinkowskiMethod::TraceMin : MinkowskiMethod::Directional;
    Scenario sc = random_scene(rng, 100, method, 0.8, 0.25);
    sc.planner.horizon = 100;
    sc.planner.max_total_iter = 60;
    if (scene < 2) {
      expect_same_plans<model::SlungFirstOrder>(sc);
    } else {
      sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
      expect_same_plans<model::SlungTimeDelay>(sc);
    }
  }
}

}  // namespace
}  // namespace slung
