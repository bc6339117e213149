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

// The continuous extension of the RK4 step: exact at both ends, within the order-3 error of a
// fine integration in between, and its Jacobians match finite differences.
TEST(FirstOrderModel, DenseOutputOfTheStep) {
  SlungFirstOrder m{FirstOrderParams{}};
  std::mt19937 rng(17);
  const double dt = 0.05;
  const double theta[4] = {0.2, 0.4, 0.6, 0.8};
  double worst = 0.0, worst_pos = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const State x = random_state(rng, 1.2);
    const Input u = random_input(rng);
    State next, ns, out[4];
    m.step_dense(x, u, dt, 4, theta, next, out);
    m.step(x, u, dt, ns);
    EXPECT_EQ((next - ns).norm(), 0.0);
    for (int j = 0; j < 4; ++j) {
      // Reference: 100 RK4 steps of dt theta / 100.
      State r = x, rn;
      for (int i = 0; i < 100; ++i) {
        m.step(r, u, dt * theta[j] / 100.0, rn);
        r = rn;
      }
      worst = std::max(worst, (out[j] - r).lpNorm<Eigen::Infinity>());
      worst_pos = std::max(worst_pos, (out[j] - r).head<6>().lpNorm<Eigen::Infinity>());
    }
    StateMatrix Ad, Aj[4];
    InputMatrix Bd, Bj[4];
    State nj, oj[4];
    m.step_dense_jacobians(x, u, dt, 4, theta, nj, Ad, Bd, oj, Aj, Bj);
    for (int j = 0; j < 4; ++j) EXPECT_LT((oj[j] - out[j]).norm(), 1e-12);
    const double h = 1e-6;
    for (int c = 0; c < kNx + kNu; ++c) {
      State xp = x, xm = x;
      Input up = u, um = u;
      if (c < kNx) {
        xp(c) += h;
        xm(c) -= h;
      } else {
        up(c - kNx) += h;
        um(c - kNx) -= h;
      }
      State np, nm, op[4], om[4];
      m.step_dense(xp, up, dt, 4, theta, np, op);
      m.step_dense(xm, um, dt, 4, theta, nm, om);
      for (int j = 0; j < 4; ++j) {
        const State col = (op[j] - om[j]) / (2 * h);
        const State an = c < kNx ? State(Aj[j].col(c)) : State(Bj[j].col(c - kNx));
        EXPECT_LT((col - an).norm(), 1e-6 * (1.0 + col.norm())) << "theta " << theta[j] << " column " << c;
      }
    }
  }
  // Order 3 over 0.05 s with these (large, random) rates: positions x_L, q within 0.1 mm (measured
  // 5e-5 m; the RK4 substep from x, the previous inter-node state, 8e-5 over all components),
  // every component within 1e-3 (measured 4e-4).
  EXPECT_LT(worst_pos, 1e-4);
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(worst, 0.0);
}

TEST(FirstOrderModel, DenseWeightsAreRK4AtTheEnd) {
  double b[4];
  dense_weights(1.0, b);
  EXPECT_NEAR(b[0], 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(b[1], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(b[2], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(b[3], 1.0 / 6.0, 1e-15);
  dense_weights(0.0, b);
  for (double v : b) EXPECT_EQ(v, 0.0);
  // Consistency: sum_i b_i(theta) = theta (exact for constant f).
  dense_weights(0.37, b);
  EXPECT_NEAR(b[0] + b[1] + b[2] + b[3], 0.37, 1e-15);
}
