#include "slung/plan/planner.hpp"

#include <gtest/gtest.h>
#include <cstdio>

using namespace slung;

TEST(PlannerSmoke, GapScenario) {
  Scenario sc;
  sc.vehicle.thrust_max = 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  Obstacle top, bottom;
  top.center = Vec3(3, 0, 2.6);
  top.semi_axes = Vec3(0.2, 2.5, 0.3);
  bottom.center = Vec3(3, 0, 0.55);
  bottom.semi_axes = Vec3(0.2, 2.5, 0.3);
  sc.obstacles = {top, bottom};
  sc.start_load = Vec3(0, 0, 1.5);
  sc.goal_load = Vec3(6, 0, 1.5);
  plan::Planner p(sc);
  auto x0 = p.model().rest_state(sc.start_load);
  auto pl = p.plan(x0, sc.goal_load);
  std::printf("status %s msg %s outer %d inner %d cost %g viol %g ms %g\n", std::string(to_string(pl.info.status)).c_str(),
              pl.info.message.c_str(), pl.info.outer_iterations, pl.info.iterations, pl.info.cost,
              pl.info.max_violation, pl.info.solve_ms);
  for (int k = 0; k <= 80; k += 8) {
    auto& x = pl.x[k];
    std::printf("k %d xL %.2f %.2f %.2f q %.2f %.2f %.2f r %.2f p %.2f f %.2f\n", k, x(0), x(1), x(2), x(3), x(4), x(5), x(12), x(13), k < 80 ? pl.u[k](0) : 0.0);
  }
}
