// Team flatness (seed Appendix A): derivatives against finite differences, the seed's explicit
// body-rate formulas, and a round trip through a forward simulation of the full team dynamics
// (3.1) with rigid cables (tension magnitudes solved from the constraint, Lagrange multipliers).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "slung/core/error.hpp"
#include "slung/flatness/team_flatness.hpp"

using namespace slung;
using namespace slung::flatness;

namespace {

// c0 + sum_m a_m sin(w_m t + phi_m) per axis, with exact derivatives of any order.
struct Sinusoid {
  Vec3 c0 = Vec3::Zero();
  struct Term {
    Vec3 amp;
    double w;
    Vec3 phase;
  };
  std::vector<Term> terms;
  Vec3 d(double t, int k) const {
    Vec3 r = k == 0 ? c0 : Vec3::Zero();
    for (const auto& tm : terms)
      for (int a = 0; a < 3; ++a)
        r[a] += tm.amp[a] * std::pow(tm.w, k) * std::sin(tm.w * t + tm.phase[a] + k * M_PI / 2);
    return r;
  }
};

struct TestTrajectory {
  Sinusoid load;
  std::vector<Sinusoid> tension;  // T_2..T_n
  FlatOutputs at(double t) const {
    FlatOutputs z;
    for (int k = 0; k < kLoadDerivatives; ++k) z.load[k] = load.d(t, k);
    z.tension.resize(tension.size());
    for (std::size_t i = 0; i < tension.size(); ++i)
      for (int k = 0; k < kTensionDerivatives; ++k) z.tension[i][k] = tension[i].d(t, k);
    return z;
  }
};

// n vehicles evenly spaced around the load with cable elevation 55 deg, hover tension shares,
// plus smooth motion of the load and of the tensions.
TestTrajectory make_trajectory(int n, double mL, double g, double amp_scale = 1.0) {
  TestTrajectory tr;
  tr.load.c0 = Vec3(0.2, -0.1, 1.0);
  tr.load.terms = {{Vec3(0.8, 0.5, 0.15) * amp_scale, 0.9, Vec3(0.0, 0.7, 1.3)},
                   {Vec3(0.1, 0.2, 0.05) * amp_scale, 2.1, Vec3(0.4, 0.0, 2.0)}};
  const double beta = 55.0 * M_PI / 180.0;
  const double Tz = mL * g / n;
  for (int i = 1; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n + 0.3;
    Sinusoid s;
    const double Th = Tz / std::tan(beta);
    s.c0 = Vec3(Th * std::cos(a), Th * std::sin(a), Tz);
    s.terms = {{Vec3(0.4, 0.3, 0.5) * amp_scale, 1.3 + 0.2 * i, Vec3(0.1 * i, 1.0, 0.5)},
               {Vec3(0.1, 0.15, 0.1) * amp_scale, 2.7, Vec3(0.0, 0.3 * i, 1.0)}};
    tr.tension.push_back(s);
  }
  return tr;
}

Mat3 test_inertia() { return Vec3(0.012, 0.014, 0.021).asDiagonal(); }

TeamFlatnessParams test_params(int n) {
  auto p = TeamFlatnessParams::uniform(n, 0.762, 0.976, 1.0, test_inertia());
  p.vehicle_mass[0] = 0.70;  // heterogeneous on purpose: the map must use each vehicle's own
  p.cable_length[n - 1] = 1.2;
  return p;
}

Vec3 vee(const Mat3& m) { return Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * 0.5; }

}  // namespace

TEST(TeamFlatness, RejectsBadSizes) {
  TeamFlatness fl(test_params(3));
  FlatOutputs z;
  z.tension.resize(1);
  try {
    fl.evaluate(z);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "tension");
  }
  EXPECT_THROW(TeamFlatness(TeamFlatnessParams::uniform(1, 1, 1, 1, Mat3::Identity())), InvalidInput);
  auto p = test_params(3);
  p.vehicle_mass[1] = -1;
  try {
    TeamFlatness bad(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "vehicle.mass");
  }
}

TEST(TeamFlatness, HoverIsLevelAndBalanced) {
  const int n = 4;
  auto p = TeamFlatnessParams::uniform(n, 0.762, 0.976, 1.0, test_inertia());
  TeamFlatness fl(p);
  auto tr = make_trajectory(n, p.load_mass, p.gravity, 0.0);
  const auto s = fl.evaluate(tr.at(0.0));
  Vec3 sumT = Vec3::Zero();
  for (const auto& v : s.vehicles) {
    sumT += v.tension[0];
    // cable points up from the load to the vehicle
    EXPECT_NEAR((v.position[0] - s.load[0]).norm(), 1.0, 1e-12);
    EXPECT_GT(v.position[0].z(), s.load[0].z());
    // thrust balances the vehicle weight and the cable pull: f z_B = m g e3 + T
    const Vec3 F = v.thrust * v.rotation.col(2);
    EXPECT_NEAR((F - (0.762 * p.gravity * Vec3::UnitZ() + v.tension[0])).norm(), 0.0, 1e-10);
    EXPECT_NEAR(v.omega.norm(), 0.0, 1e-12);
    EXPECT_NEAR(v.moment.norm(), 0.0, 1e-12);
    // tilted toward the outside (the cable pulls it inward): the thrust has a horizontal
    // component along T
    EXPECT_GT(F.head<2>().dot(v.tension[0].head<2>()), 0.0);
  }
  EXPECT_NEAR((sumT - p.load_mass * p.gravity * Vec3::UnitZ()).norm(), 0.0, 1e-10);
}

TEST(TeamFlatness, DerivativesMatchFiniteDifferences) {
  for (int n : {3, 5}) {
    const auto p = test_params(n);
    TeamFlatness fl(p);
    const auto tr = make_trajectory(n, p.load_mass, p.gravity);
    const double h = 1e-4;
    for (double t : {0.3, 1.7, 2.9}) {
      const auto s = fl.evaluate(tr.at(t));
      const auto sp = fl.evaluate(tr.at(t + h));
      const auto sm = fl.evaluate(tr.at(t - h));
      ASSERT_TRUE(all_finite(s));
      for (int i = 0; i < n; ++i) {
        const auto& v = s.vehicles[i];
        const auto& vp = sp.vehicles[i];
        const auto& vm = sm.vehicles[i];
        const double tol = 2e-5;
        for (int k = 0; k < 4; ++k) {
          const Vec3 fd = (vp.position[k] - vm.position[k]) / (2 * h);
          EXPECT_NEAR((fd - v.position[k + 1]).norm(), 0.0, tol * (1 + fd.norm())) << "n " << n << " i " << i << " k " << k;
          const Vec3 fq = (vp.q[k] - vm.q[k]) / (2 * h);
          EXPECT_NEAR((fq - v.q[k + 1]).norm(), 0.0, tol * (1 + fq.norm()));
        }
        if (i == 0)  // T_1 derivatives from (A.1)
          for (int k = 0; k < 4; ++k) {
            const Vec3 fd = (vp.tension[k] - vm.tension[k]) / (2 * h);
            EXPECT_NEAR((fd - v.tension[k + 1]).norm(), 0.0, tol * (1 + fd.norm()));
          }
        EXPECT_NEAR((vp.thrust - vm.thrust) / (2 * h), v.thrust_rate, tol * (1 + std::abs(v.thrust_rate)));
        EXPECT_NEAR((vp.thrust_rate - vm.thrust_rate) / (2 * h), v.thrust_accel, tol * (1 + std::abs(v.thrust_accel)));
        // Omega from finite differences of R: hat(Omega) = R^T dR/dt
        const Vec3 w_fd = vee(v.rotation.transpose() * (vp.rotation - vm.rotation) / (2 * h));
        EXPECT_NEAR((w_fd - v.omega).norm(), 0.0, tol * (1 + v.omega.norm()));
        const Vec3 wd_fd = (vp.omega - vm.omega) / (2 * h);
        EXPECT_NEAR((wd_fd - v.omega_dot).norm(), 0.0, tol * (1 + wd_fd.norm()));
        // Newton for the vehicle: m a_i = f R e3 - m g e3 - T_i
        const double m = p.vehicle_mass[i];
        const Vec3 res = m * v.position[2] - (v.thrust * v.rotation.col(2) - m * p.gravity * Vec3::UnitZ() - v.tension[0]);
        EXPECT_NEAR(res.norm(), 0.0, 1e-9);
        // zero yaw (ZYX): x_B has no world-y component
        EXPECT_NEAR(v.rotation(1, 0), 0.0, 1e-12);
        // quaternion and rotation agree
        EXPECT_NEAR((v.attitude.toRotationMatrix() - v.rotation).norm(), 0.0, 1e-12);
        // the seed's explicit formulas (A.8), (A.10), (A.13) give the same rates
        const Vec3 w_seed = body_rates_seed(v.rotation, v.thrust, m, v.position[3], v.tension[1]);
        EXPECT_NEAR((w_seed - v.omega).norm(), 0.0, 1e-9 * (1 + v.omega.norm()));
      }
      // load equation (A.1)
      Vec3 sumT = Vec3::Zero();
      for (const auto& v : s.vehicles) sumT += v.tension[0];
      EXPECT_NEAR((p.load_mass * (s.load[2] + p.gravity * Vec3::UnitZ()) - sumT).norm(), 0.0, 1e-10);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Forward simulation of (3.1): rigid-body vehicles, point-mass load, rigid massless cables.
// The tension magnitudes lambda_i are the Lagrange multipliers of |x_i - x_L| = l_i: from
//   d^2/dt^2 (|x_i - x_L|^2 / 2) = 0  ->  q_i . (a_i - a_L) = -|v_i - v_L|^2 / l_i
// with a_L = sum_j lambda_j q_j / m_L - g e3 and a_i = (f_i z_i - lambda_i q_i)/m_i - g e3:
//   lambda_i / m_i + sum_j (q_i . q_j) lambda_j / m_L = f_i q_i . z_i / m_i + |v_i - v_L|^2 / l_i.
// Baumgarte terms keep the constraint from drifting.
namespace {

struct SimState {
  Vec3 xL, vL;
  std::vector<Vec3> x, v, w;
  std::vector<Mat3> R;
};

struct SimDeriv {
  Vec3 dxL, dvL;
  std::vector<Vec3> dx, dv, dw;
  std::vector<Mat3> dR;
};

Mat3 hat(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

SimDeriv dynamics(const TeamFlatnessParams& p, const SimState& s, const std::vector<double>& f,
                  const std::vector<Vec3>& M) {
  const int n = p.count();
  const double g = p.gravity;
  Eigen::MatrixXd A(n, n);
  Eigen::VectorXd b(n);
  std::vector<Vec3> q(n);
  for (int i = 0; i < n; ++i) q[i] = (s.x[i] - s.xL) / (s.x[i] - s.xL).norm();
  const double kp = 100.0, kd = 20.0;  // Baumgarte stabilization of the length constraint
  for (int i = 0; i < n; ++i) {
    const Vec3 r = s.x[i] - s.xL, dv = s.v[i] - s.vL;
    const double li = p.cable_length[i];
    const double c = 0.5 * (r.squaredNorm() - li * li), cd = r.dot(dv);
    for (int j = 0; j < n; ++j) A(i, j) = q[i].dot(q[j]) / p.load_mass;
    A(i, i) += 1.0 / p.vehicle_mass[i];
    // r.(a_i - a_L) + |dv|^2 = -kp c - kd cd ; divide by |r|
    b(i) = f[i] * q[i].dot(s.R[i].col(2)) / p.vehicle_mass[i] + (dv.squaredNorm() + kp * c + kd * cd) / r.norm();
  }
  const Eigen::VectorXd lam = A.ldlt().solve(b);
  SimDeriv d;
  d.dxL = s.vL;
  d.dvL = -g * Vec3::UnitZ();
  for (int j = 0; j < n; ++j) d.dvL += lam(j) * q[j] / p.load_mass;
  d.dx.resize(n);
  d.dv.resize(n);
  d.dw.resize(n);
  d.dR.resize(n);
  for (int i = 0; i < n; ++i) {
    d.dx[i] = s.v[i];
    d.dv[i] = (f[i] * s.R[i].col(2) - lam(i) * q[i]) / p.vehicle_mass[i] - g * Vec3::UnitZ();
    d.dR[i] = s.R[i] * hat(s.w[i]);
    const Mat3& J = p.inertia[i];
    d.dw[i] = J.inverse() * (M[i] - s.w[i].cross(J * s.w[i]));
  }
  return d;
}

SimState axpy(const SimState& s, double h, const SimDeriv& d) {
  SimState r = s;
  r.xL += h * d.dxL;
  r.vL += h * d.dvL;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    r.x[i] += h * d.dx[i];
    r.v[i] += h * d.dv[i];
    r.w[i] += h * d.dw[i];
    r.R[i] += h * d.dR[i];
  }
  return r;
}

struct RoundTripError {
  double load = 0, vehicle = 0, attitude = 0, load_vel = 0;
};

// Simulates the flatness feed-forward f_i(t), M_i(t) from the exact initial state for `duration`.
RoundTripError round_trip(const TeamFlatnessParams& p, const TestTrajectory& tr, double duration,
                          const std::function<void(TeamFlatState&)>& corrupt = {}) {
  TeamFlatness fl(p);
  const int n = p.count();
  auto plan = [&](double t) {
    auto s = fl.evaluate(tr.at(t));
    if (corrupt) corrupt(s);
    return s;
  };
  auto inputs = [&](double t, std::vector<double>& f, std::vector<Vec3>& M) {
    const auto s = plan(t);
    f.resize(n);
    M.resize(n);
    for (int i = 0; i < n; ++i) {
      f[i] = s.vehicles[i].thrust;
      M[i] = s.vehicles[i].moment;
    }
  };
  const auto s0 = plan(0.0);
  SimState x;
  x.xL = s0.load[0];
  x.vL = s0.load[1];
  for (const auto& v : s0.vehicles) {
    x.x.push_back(v.position[0]);
    x.v.push_back(v.position[1]);
    x.R.push_back(v.rotation);
    x.w.push_back(v.omega);
  }
  const double h = 1e-3;
  const int steps = static_cast<int>(std::lround(duration / h));
  std::vector<double> f;
  std::vector<Vec3> M;
  RoundTripError err;
  for (int k = 0; k < steps; ++k) {
    const double t = k * h;
    inputs(t, f, M);
    const auto k1 = dynamics(p, x, f, M);
    inputs(t + 0.5 * h, f, M);
    const auto k2 = dynamics(p, axpy(x, 0.5 * h, k1), f, M);
    const auto k3 = dynamics(p, axpy(x, 0.5 * h, k2), f, M);
    inputs(t + h, f, M);
    const auto k4 = dynamics(p, axpy(x, h, k3), f, M);
    SimDeriv sum = k1;
    sum.dxL = (k1.dxL + 2 * k2.dxL + 2 * k3.dxL + k4.dxL) / 6;
    sum.dvL = (k1.dvL + 2 * k2.dvL + 2 * k3.dvL + k4.dvL) / 6;
    for (int i = 0; i < n; ++i) {
      sum.dx[i] = (k1.dx[i] + 2 * k2.dx[i] + 2 * k3.dx[i] + k4.dx[i]) / 6;
      sum.dv[i] = (k1.dv[i] + 2 * k2.dv[i] + 2 * k3.dv[i] + k4.dv[i]) / 6;
      sum.dw[i] = (k1.dw[i] + 2 * k2.dw[i] + 2 * k3.dw[i] + k4.dw[i]) / 6;
      sum.dR[i] = (k1.dR[i] + 2 * k2.dR[i] + 2 * k3.dR[i] + k4.dR[i]) / 6;
    }
    x = axpy(x, h, sum);
    for (auto& R : x.R) {  // re-orthonormalize
      Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      R = svd.matrixU() * svd.matrixV().transpose();
    }
    const auto ref = fl.evaluate(tr.at(t + h));  // the uncorrupted plan
    err.load = std::max(err.load, (x.xL - ref.load[0]).norm());
    err.load_vel = std::max(err.load_vel, (x.vL - ref.load[1]).norm());
    for (int i = 0; i < n; ++i) {
      err.vehicle = std::max(err.vehicle, (x.x[i] - ref.vehicles[i].position[0]).norm());
      err.attitude = std::max(err.attitude, vee(ref.vehicles[i].rotation.transpose() * x.R[i]).norm());
    }
  }
  return err;
}

}  // namespace

TEST(TeamFlatness, RoundTripThroughFullDynamics) {
  for (int n : {3, 4}) {
    const auto p = test_params(n);
    const auto tr = make_trajectory(n, p.load_mass, p.gravity);
    const auto e = round_trip(p, tr, 3.0);
    std::printf("n=%d round trip max errors: load %.2e m, load vel %.2e m/s, vehicle %.2e m, attitude %.2e rad\n", n,
                e.load, e.load_vel, e.vehicle, e.attitude);
    EXPECT_LT(e.load, 1e-4) << n;
    EXPECT_LT(e.load_vel, 1e-4) << n;
    EXPECT_LT(e.vehicle, 1e-4) << n;
    EXPECT_LT(e.attitude, 1e-4) << n;
  }
}

// The round trip must detect a wrong sign anywhere in the map: flipping the gyroscopic term,
// the tension term of the thrust, or the sign of one body-rate component makes it drift.
TEST(TeamFlatness, RoundTripDetectsSignErrors) {
  const int n = 3;
  const auto p = test_params(n);
  const auto tr = make_trajectory(n, p.load_mass, p.gravity);
  const std::vector<std::function<void(TeamFlatState&)>> corruptions = {
      [&](TeamFlatState& s) {  // moment with the wrong angular acceleration sign
        for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
          auto& v = s.vehicles[i];
          v.moment = p.inertia[i] * (-v.omega_dot) + v.omega.cross(p.inertia[i] * v.omega);
        }
      },
      [&](TeamFlatState& s) {  // thrust with the cable pull added instead of subtracted
        for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
          auto& v = s.vehicles[i];
          const Vec3 F = p.vehicle_mass[i] * (v.position[2] + p.gravity * Vec3::UnitZ()) - v.tension[0];
          v.thrust = F.dot(v.rotation.col(2));
        }
      },
      [&](TeamFlatState& s) {  // gyroscopic term with the wrong sign
        for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
          auto& v = s.vehicles[i];
          v.moment = p.inertia[i] * v.omega_dot - v.omega.cross(p.inertia[i] * v.omega);
        }
      },
  };
  for (std::size_t c = 0; c < corruptions.size(); ++c) {
    const auto e = round_trip(p, tr, 3.0, corruptions[c]);
    std::printf("corruption %zu: load %.2e m, vehicle %.2e m, attitude %.2e rad\n", c, e.load, e.vehicle, e.attitude);
    EXPECT_GT(std::max({e.load, e.vehicle, e.attitude}), 1e-2) << "corruption " << c << " went unnoticed";
  }
}
