// The geometric nominal controller and the MPC's delay compensation on their own (docs/controller.md).
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <vector>

#include "slung/control/geometric.hpp"
#include "slung/control/mpc.hpp"
#include "slung/io/scenario_io.hpp"
#include "support/test_support.hpp"

using namespace slung;
using model::Idx;

namespace {
using slung::test_support::example;
}  // namespace

TEST(GeometricController, ReturnsHoverAtTheReference) {
  const model::SlungFirstOrder m{model::FirstOrderParams{}};
  const control::GeometricController g(m);
  const model::State xr = m.rest_state(Vec3(1, 2, 1.5));
  const model::Input u = g.control(m, xr, xr, Vec3::Zero());
  EXPECT_NEAR(u(0), m.hover_input()(0), 1e-9);
  EXPECT_NEAR(u(1), 0.0, 1e-12);
  EXPECT_NEAR(u(2), 0.0, 1e-12);
}

// On the first-order model from 0.5 m off (and a swinging cable), the controller alone brings the
// load to the reference and damps the swing, with bounded tilt.
TEST(GeometricController, StabilizesTheFirstOrderModel) {
  const model::SlungFirstOrder m{model::FirstOrderParams{}};
  const control::GeometricController g(m);
  const model::State xr = m.rest_state(Vec3(0, 0, 1.5));
  model::State x = m.rest_state(Vec3(0.4, -0.3, 1.4));
  x.segment<3>(Idx::w) = Vec3(0.3, 0.2, 0.0);
  double max_tilt = 0.0;
  model::State xn;
  for (int k = 0; k < 1000; ++k) {  // 10 s at 100 Hz
    const model::Input u = g.control(m, x, xr, Vec3::Zero());
    max_tilt = std::max(max_tilt, std::hypot(x(Idx::roll), x(Idx::pitch)));
    m.step(x, u, 0.01, xn);
    x = xn;
  }
  EXPECT_LT((x.segment<3>(Idx::xL) - xr.segment<3>(Idx::xL)).norm(), 0.02);
  EXPECT_LT(x.segment<3>(Idx::vL).norm(), 0.02);
  EXPECT_LT(x.segment<3>(Idx::w).norm(), 0.02);
  EXPECT_LT(max_tilt, 0.6);
}

// Delay compensation: the plant applies each input `delay` late. An MPC that knows the delay
// (controller.input_delay: it solves from the state predicted with the inputs already sent) flies
// closer to the best a delayed plant can do, the undelayed closed loop shifted by the delay, than
// one that assumes none.
TEST(Mpc, DelayCompensationRecoversTheUndelayedResponse) {
  const double delay = 0.06;
  // Load positions of 4 s of regulation from a 0.6 m offset: plant delay `plant`, MPC assumes `assumed`.
  auto fly = [&](double plant, double assumed) {
    Scenario sc = example("free.yaml");
    sc.controller.input_delay = assumed;
    control::Mpc mpc(sc);
    const model::SlungFirstOrder& m = mpc.model();
    const Vec3 goal(0, 0, 1.5);
    mpc.set_goal(goal);
    model::State x = m.rest_state(goal + Vec3(0.6, 0.0, 0.0)), xn;
    std::deque<model::Input> pipe(static_cast<std::size_t>(std::lround(plant / 0.01)), m.hover_input());
    std::vector<Vec3> path;
    for (int k = 0; k < 400; ++k) {
      pipe.push_back(mpc.step(0.01 * k, x));
      const model::Input u = pipe.front();
      pipe.pop_front();
      m.step(x, u, 0.01, xn);
      x = xn;
      path.push_back(x.segment<3>(Idx::xL));
    }
    return path;
  };
  const auto ideal = fly(0.0, 0.0), with = fly(delay, delay), without = fly(delay, 0.0);
  const std::size_t shift = static_cast<std::size_t>(std::lround(delay / 0.01));
  auto gap = [&](const std::vector<Vec3>& p) {
    double e2 = 0.0;
    for (std::size_t i = shift; i < p.size(); ++i) e2 += (p[i] - ideal[i - shift]).squaredNorm();
    return std::sqrt(e2 / static_cast<double>(p.size() - shift));
  };
  // With the plant equal to the MPC's model the prediction is exact: the delayed flight is the
  // undelayed one, shifted (to rounding).
  EXPECT_LT(gap(with), 1e-9);
  EXPECT_LT(gap(with), gap(without)) << "compensated " << gap(with) << " m, uncompensated " << gap(without) << " m";
}
