// Tests of the time-delay (Pade) planning model, slung/model/time_delay.hpp (docs/model_time_delay.md).
#include "slung/model/time_delay.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "slung/core/error.hpp"
#include "slung/model/first_order.hpp"

using namespace slung;
using namespace slung::model;

namespace {


TimeDelayState random_td_state(std::mt19937& rng, double l) {
  std::normal_distribution<double> n(0.0, 1.0);
  TimeDelayState x;
  for (int i = 0; i < kTdNx; ++i) x(i) = n(rng);
  Vec3 q(0.3 * n(rng), 0.3 * n(rng), 1.0);
  q = q.normalized() * l;
  Vec3 w(n(rng), n(rng), n(rng));
  w -= w.dot(q) / q.squaredNorm() * q;  // w perpendicular to q, as in the physical system
  x.segment<3>(TdIdx::q) = q;
  x.segment<3>(TdIdx::w) = w;
  x(TdIdx::Fx) = 4.0 * n(rng);  // [N] about 10 deg of tilt at hover thrust
  x(TdIdx::Fy) = 4.0 * n(rng);
  return x;
}

TimeDelayInput random_td_input(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return TimeDelayInput(4.0 * n(rng), 4.0 * n(rng), 25.0 + 3.0 * n(rng));
}

// Central differences with step h = 1e-6 on quantities of size |f| <= ~100: the truncation error is
// O(h^2 |f'''|) ~ 1e-10 and the rounding error eps |f| / h ~ 1e-8, so a relative tolerance of 1e-6
// (discrete) / 1e-5 (continuous) leaves two orders of margin and still catches any wrong term (the
// smallest nonzero Jacobian terms here are O(0.01)).
constexpr double kFdStep = 1e-6;

}  // namespace

TEST(TimeDelayModel, HoverIsEquilibrium) {
  const TimeDelayParams p;
  SlungTimeDelay m{p};
  const TimeDelayState x = m.rest_state(Vec3(1, 2, 3));
  TimeDelayState xdot;
  m.dynamics(x, m.hover_input(), xdot);
  EXPECT_LT(xdot.norm(), 1e-12);
  EXPECT_NEAR(m.tension(x, m.hover_input()), p.mass_load * p.gravity, 1e-9);
  EXPECT_LT((SlungTimeDelay::force(x, m.hover_input()) - Vec3(0, 0, (p.mass_vehicle + p.mass_load) * p.gravity)).norm(),
            1e-12);
  EXPECT_LT((SlungTimeDelay::vehicle_position(x) - Vec3(1, 2, 3 + p.cable_length)).norm(), 1e-15);
  TimeDelayState next;
  m.step(x, m.hover_input(), 0.05, next);
  EXPECT_LT((next - x).norm(), 1e-12);
}

TEST(TimeDelayModel, ParamsFromScenarioAndBadDelay) {
  Scenario sc;
  sc.vehicle.mass = 3.0;
  sc.load.mass = 0.5;
  sc.cable.length = 2.0;
  EXPECT_EQ(TimeDelayParams::from(sc).delay, kDefaultHorizontalDelay);
  sc.vehicle.attitude_delay = 0.07;
  const TimeDelayParams p = TimeDelayParams::from(sc);
  EXPECT_EQ(p.mass_vehicle, 3.0);
  EXPECT_EQ(p.mass_load, 0.5);
  EXPECT_EQ(p.cable_length, 2.0);
  EXPECT_EQ(p.gravity, sc.gravity);
  EXPECT_EQ(p.delay, 0.07);
  TimeDelayParams bad;
  bad.delay = 0.0;
  EXPECT_THROW(SlungTimeDelay{bad}, InvalidInput);
  bad.delay = -0.1;
  EXPECT_THROW(SlungTimeDelay{bad}, InvalidInput);
}

// The translational part is the first-order model's with F = f n replaced by the delivered force:
// at the same (x_L, q, v_L, w) and the same thrust vector both give the same derivative.
TEST(TimeDelayModel, TranslationalPartEqualsFirstOrderModel) {
  SlungTimeDelay td{TimeDelayParams{}};
  SlungFirstOrder fo{FirstOrderParams{}};
  std::mt19937 rng(23);
  for (int trial = 0; trial < 10; ++trial) {
    const TimeDelayState x = random_td_state(rng, 1.2);
    const TimeDelayInput u = random_td_input(rng);
    const Vec3 F = SlungTimeDelay::force(x, u);
    State xf;
    xf.head<12>() = x.head<12>();
    double roll = 0.0, pitch = 0.0;
    roll_pitch_from_direction(F.normalized(), roll, pitch);
    xf(Idx::roll) = roll;
    xf(Idx::pitch) = pitch;
    TimeDelayState xd;
    State xfd;
    td.dynamics(x, u, xd);
    fo.dynamics(xf, Input(F.norm(), 0.0, 0.0), xfd);
    EXPECT_LT((xd.head<12>() - xfd.head<12>()).norm(), 1e-10);
  }
}

TEST(TimeDelayModel, ContinuousJacobiansMatchFiniteDifferences) {
  SlungTimeDelay m{TimeDelayParams{}};
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const TimeDelayState x = random_td_state(rng, 1.2);
    const TimeDelayInput u = random_td_input(rng);
    TimeDelayState f0, f1, fp, fm;
    TimeDelayStateMatrix A;
    TimeDelayInputMatrix B;
    m.dynamics_jacobians(x, u, f0, A, B);
    m.dynamics(x, u, f1);
    EXPECT_LT((f0 - f1).norm(), 1e-12);
    for (int j = 0; j < kTdNx; ++j) {
      TimeDelayState xp = x, xm = x;
      xp(j) += kFdStep;
      xm(j) -= kFdStep;
      m.dynamics(xp, u, fp);
      m.dynamics(xm, u, fm);
      const TimeDelayState col = (fp - fm) / (2 * kFdStep);
      EXPECT_LT((col - A.col(j)).norm(), 1e-5 * (1.0 + col.norm())) << "trial " << trial << " column " << j;
    }
    for (int j = 0; j < kTdNu; ++j) {
      TimeDelayInput up = u, um = u;
      up(j) += kFdStep;
      um(j) -= kFdStep;
      m.dynamics(x, up, fp);
      m.dynamics(x, um, fm);
      const TimeDelayState col = (fp - fm) / (2 * kFdStep);
      EXPECT_LT((col - B.col(j)).norm(), 1e-5 * (1.0 + col.norm())) << "trial " << trial << " input " << j;
    }
  }
}

TEST(TimeDelayModel, DiscreteJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(11);
  for (const double delay : {0.05, kDefaultHorizontalDelay, 0.3}) {
    TimeDelayParams p;
    p.delay = delay;
    SlungTimeDelay m{p};
    for (int trial = 0; trial < 8; ++trial) {
      const TimeDelayState x = random_td_state(rng, 1.2);
      const TimeDelayInput u = random_td_input(rng);
      const double dt = 0.05;  // the planner's step; 2 dt / gamma_h up to 2 (RK4 stable below 2.78)
      TimeDelayState nx, ns, np, nm;
      TimeDelayStateMatrix Ad;
      TimeDelayInputMatrix Bd;
      m.step_jacobians(x, u, dt, nx, Ad, Bd);
      m.step(x, u, dt, ns);
      EXPECT_LT((nx - ns).norm(), 1e-12);
      for (int j = 0; j < kTdNx; ++j) {
        TimeDelayState xp = x, xm = x;
        xp(j) += kFdStep;
        xm(j) -= kFdStep;
        m.step(xp, u, dt, np);
        m.step(xm, u, dt, nm);
        const TimeDelayState col = (np - nm) / (2 * kFdStep);
        EXPECT_LT((col - Ad.col(j)).norm(), 1e-6 * (1.0 + col.norm())) << "delay " << delay << " column " << j;
      }
      for (int j = 0; j < kTdNu; ++j) {
        TimeDelayInput up = u, um = u;
        up(j) += kFdStep;
        um(j) -= kFdStep;
        m.step(x, up, dt, np);
        m.step(x, um, dt, nm);
        const TimeDelayState col = (np - nm) / (2 * kFdStep);
        EXPECT_LT((col - Bd.col(j)).norm(), 1e-6 * (1.0 + col.norm())) << "delay " << delay << " input " << j;
      }
    }
  }
}

// Step of the desired horizontal force: the first-order Pade output is F(t) = F_des (1 - 2 e^{-2t/g})
// (it starts at -F_des, the non-minimum-phase undershoot of the all-pass approximant, crosses 0 at
// g ln2 / 2, reaches 50 % at g ln2 and 63 % at 0.85 g); its mean delay, the area
// int (F_des - F) dt / F_des, is exactly g, as for e^{-g s}. The vertical channel has no delay.
TEST(TimeDelayModel, StepResponseHasTheMeanDelayOfGamma) {
  TimeDelayParams p;
  SlungTimeDelay m{p};
  const double g = p.delay, h = 1e-3, Fd = 2.0;
  TimeDelayState x = m.rest_state(Vec3::Zero());
  TimeDelayInput u = m.hover_input();
  u(TdUIdx::Fx) = Fd;
  u(TdUIdx::Fz) += 1.0;
  EXPECT_NEAR(SlungTimeDelay::force(x, u).x(), -Fd, 1e-15);
  EXPECT_NEAR(SlungTimeDelay::force(x, u).z(), u(TdUIdx::Fz), 1e-15);
  double area = 0.0, worst = 0.0, t50 = -1.0;
  const int n = static_cast<int>(std::lround(10 * g / h));
  double F_prev = SlungTimeDelay::force(x, u).x();
  for (int k = 1; k <= n; ++k) {
    TimeDelayState next;
    m.step(x, u, h, next);
    x = next;
    const double t = k * h, F = SlungTimeDelay::force(x, u).x();
    worst = std::max(worst, std::abs(F - Fd * (1.0 - 2.0 * std::exp(-2.0 * t / g))));
    area += 0.5 * h * ((Fd - F_prev) + (Fd - F));  // trapezoid
    if (t50 < 0 && F >= 0.5 * Fd) t50 = t - h * (F - 0.5 * Fd) / (F - F_prev);
    F_prev = F;
    EXPECT_NEAR(x(TdIdx::Fy), 0.0, 1e-15);
  }
  EXPECT_LT(worst, 1e-8);  // RK4 global error ~ (2h/g)^4 / 120 = 7e-10 relative (measured 1.0e-9 N of 2 N)
  EXPECT_NEAR(area / Fd, g, 1e-4 * g + 1e-6);   // + tail e^{-20} and trapezoid O(h^2)
  EXPECT_NEAR(t50, g * std::log(2.0), 1e-5);
}

// A slow sinusoid (the identification periods 5-10 s) through the model matches the exactly
// delayed sinusoid: the all-pass Pade has gain 1 and phase -2 atan(w g / 2) = -w g + (w g)^3 / 12 - ...,
// so the error is ~ A (w g)^3 / 12 (2.7e-4 A at 5 s, default g). A delay 20 % off is 10x worse.
TEST(TimeDelayModel, SlowSinusoidIsDelayedByGamma) {
  TimeDelayParams p;
  SlungTimeDelay m{p};
  const double g = p.delay, h = 1e-3, A = 3.0;
  for (const double period : {5.0, 10.0}) {
    const double w = 2 * kPi / period;
    auto desired = [&](double t) { return A * std::sin(w * t); };
    TimeDelayState x = m.rest_state(Vec3::Zero());
    double worst = 0.0, worst_off = 0.0;
    for (int k = 0; k < static_cast<int>(2 * period / h); ++k) {
      TimeDelayInput u = m.hover_input();
      u(TdUIdx::Fx) = desired((k + 0.5) * h);  // midpoint hold: the continuous input to O(h^2)
      TimeDelayState next;
      m.step(x, u, h, next);
      x = next;
      const double t = (k + 1) * h;
      if (t < 1.0) continue;  // transient of the pole -2/g (e^{-17}) and of the start at rest
      TimeDelayInput ut = u;
      ut(TdUIdx::Fx) = desired(t);
      const double F = SlungTimeDelay::force(x, ut).x();
      worst = std::max(worst, std::abs(F - desired(t - g)));
      worst_off = std::max(worst_off, std::abs(F - desired(t - 1.2 * g)));
    }
    const double bound = A * std::pow(w * g, 3) / 12.0;
    EXPECT_LT(worst, 1.2 * bound + 1e-5) << "period " << period;
    EXPECT_GT(worst_off, 10.0 * worst) << "period " << period;
  }
}

// |q| = l and w . q = 0 are invariants of the continuous model; RK4 keeps them to its local error
// O(h^5) per step: after 5 s at 100 Hz of varying force commands (tilts ~ 10 deg, swinging load),
// the drift is measured ~1e-7 m; 1e-5 leaves margin.
TEST(TimeDelayModel, CableConstraintPreservedByRK4) {
  SlungTimeDelay m{TimeDelayParams{}};
  std::mt19937 rng(3);
  TimeDelayState x = random_td_state(rng, 1.2);
  x.segment<3>(TdIdx::w) *= 0.5;
  const double h = 0.01;
  for (int k = 0; k < 500; ++k) {
    const double t = k * h;
    TimeDelayInput u = m.hover_input();
    u(TdUIdx::Fx) = 4.0 * std::sin(2 * kPi * t / 1.7);
    u(TdUIdx::Fy) = 3.0 * std::cos(2 * kPi * t / 2.3);
    u(TdUIdx::Fz) *= 1.0 + 0.05 * std::sin(2 * kPi * t / 3.1);
    TimeDelayState nx;
    m.step(x, u, h, nx);
    x = nx;
  }
  const Vec3 q = x.segment<3>(TdIdx::q), w = x.segment<3>(TdIdx::w);
  EXPECT_NEAR(q.norm(), 1.2, 1e-5);
  EXPECT_NEAR(w.dot(q), 0.0, 1e-5);
}
