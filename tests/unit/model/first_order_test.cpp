#include "slung/model/first_order.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace slung;
using namespace slung::model;

namespace {

State random_state(std::mt19937& rng, double l) {
  std::normal_distribution<double> n(0.0, 1.0);
  State x;
  for (int i = 0; i < kNx; ++i) x(i) = n(rng);
  Vec3 q(0.3 * n(rng), 0.3 * n(rng), 1.0);
  q = q.normalized() * l;
  Vec3 w(n(rng), n(rng), n(rng));
  w -= w.dot(q) / q.squaredNorm() * q;  // w perpendicular to q, as in the physical system
  x.segment<3>(Idx::q) = q;
  x.segment<3>(Idx::w) = w;
  x(Idx::roll) = 0.3 * n(rng);
  x(Idx::pitch) = 0.3 * n(rng);
  return x;
}

Input random_input(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Input(25.0 + 3.0 * n(rng), 0.2 * n(rng), 0.2 * n(rng));
}

}  // namespace

TEST(FirstOrderModel, HoverIsEquilibrium) {
  SlungFirstOrder m{FirstOrderParams{}};
  State x = m.rest_state(Vec3(1, 2, 3)), xdot;
  m.dynamics(x, m.hover_input(), xdot);
  EXPECT_LT(xdot.norm(), 1e-12);
  EXPECT_NEAR(m.tension(x, m.hover_input()), 0.152 * 9.81, 1e-9);
}

TEST(FirstOrderModel, ContinuousJacobiansMatchFiniteDifferences) {
  SlungFirstOrder m{FirstOrderParams{}};
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const State x = random_state(rng, 1.2);
    const Input u = random_input(rng);
    State f0, fp, fm;
    StateMatrix A;
    InputMatrix B;
    m.dynamics_jacobians(x, u, f0, A, B);
    State f1;
    m.dynamics(x, u, f1);
    EXPECT_LT((f0 - f1).norm(), 1e-12);
    const double h = 1e-6;
    for (int j = 0; j < kNx; ++j) {
      State xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      m.dynamics(xp, u, fp);
      m.dynamics(xm, u, fm);
      const State col = (fp - fm) / (2 * h);
      EXPECT_LT((col - A.col(j)).norm(), 1e-5 * (1.0 + col.norm())) << "column " << j;
    }
    for (int j = 0; j < kNu; ++j) {
      Input up = u, um = u;
      up(j) += h;
      um(j) -= h;
      m.dynamics(x, up, fp);
      m.dynamics(x, um, fm);
      const State col = (fp - fm) / (2 * h);
      EXPECT_LT((col - B.col(j)).norm(), 1e-5 * (1.0 + col.norm())) << "input " << j;
    }
  }
}

TEST(FirstOrderModel, DiscreteJacobiansMatchFiniteDifferences) {
  SlungFirstOrder m{FirstOrderParams{}};
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const State x = random_state(rng, 1.2);
    const Input u = random_input(rng);
    const double dt = 0.05;
    State nx, np, nm;
    StateMatrix Ad;
    InputMatrix Bd;
    m.step_jacobians(x, u, dt, nx, Ad, Bd);
    State ns;
    m.step(x, u, dt, ns);
    EXPECT_LT((nx - ns).norm(), 1e-12);
    const double h = 1e-6;
    for (int j = 0; j < kNx; ++j) {
      State xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      m.step(xp, u, dt, np);
      m.step(xm, u, dt, nm);
      const State col = (np - nm) / (2 * h);
      EXPECT_LT((col - Ad.col(j)).norm(), 1e-6 * (1.0 + col.norm())) << "column " << j;
    }
    for (int j = 0; j < kNu; ++j) {
      Input up = u, um = u;
      up(j) += h;
      um(j) -= h;
      m.step(x, up, dt, np);
      m.step(x, um, dt, nm);
      const State col = (np - nm) / (2 * h);
      EXPECT_LT((col - Bd.col(j)).norm(), 1e-6 * (1.0 + col.norm())) << "input " << j;
    }
  }
}

// Pendulum physics: with the vehicle held by a thrust that keeps total momentum balance, the
// cable keeps its length and w stays perpendicular to q (invariants of the continuous model).
TEST(FirstOrderModel, CableInvariantsArePreservedByRK4) {
  SlungFirstOrder m{FirstOrderParams{}};
  std::mt19937 rng(3);
  State x = random_state(rng, 1.2);
  x.segment<3>(Idx::w) *= 0.5;
  const Input u = m.hover_input();
  for (int k = 0; k < 200; ++k) {
    State nx;
    m.step(x, u, 0.01, nx);
    x = nx;
  }
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  EXPECT_NEAR(q.norm(), 1.2, 1e-5);
  EXPECT_NEAR(w.dot(q), 0.0, 1e-5);
}

// Newton check: total force on the system equals total momentum rate,
// (m_M + m_L) a_L + m_M q'' = F - (m_M + m_L) g e3, and the load feels only tension and gravity.
TEST(FirstOrderModel, NewtonBalance) {
  FirstOrderParams p;
  SlungFirstOrder m{p};
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const State x = random_state(rng, p.cable_length);
    const Input u = random_input(rng);
    State xdot;
    m.dynamics(x, u, xdot);
    // Vehicle acceleration by finite differences of the vehicle velocity along the flow.
    const double h = 1e-6;
    State xp = x + h * xdot, xm = x - h * xdot;
    const Vec3 aM = (SlungFirstOrder::vehicle_velocity(xp) - SlungFirstOrder::vehicle_velocity(xm)) / (2 * h);
    const Vec3 aL = xdot.segment<3>(Idx::vL);
    const Vec3 F = u(0) * thrust_direction(x(Idx::roll), x(Idx::pitch));
    const Vec3 g(0, 0, -p.gravity);
    const Vec3 lhs = p.mass_vehicle * aM + p.mass_load * aL;
    EXPECT_LT((lhs - (F + (p.mass_vehicle + p.mass_load) * g)).norm(), 1e-5);
    // Load force m_L (a_L - g) is along the cable q.
    const Vec3 load_force = p.mass_load * (aL - g);
    EXPECT_LT(load_force.cross(x.segment<3>(Idx::q).normalized()).norm(), 1e-9 * (1 + load_force.norm()));
  }
}

TEST(FirstOrderModel, ThrustDirectionRoundTrip) {
  for (double r = -0.6; r <= 0.6; r += 0.2)
    for (double pch = -0.6; pch <= 0.6; pch += 0.2) {
      double r2, p2;
      roll_pitch_from_direction(thrust_direction(r, pch), r2, p2);
      EXPECT_NEAR(r, r2, 1e-12);
      EXPECT_NEAR(pch, p2, 1e-12);
    }
}
