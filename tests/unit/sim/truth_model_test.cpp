// Truth model, flight-controller model and disturbances (docs/truth_model.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "slung/core/error.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/sim/multirotor_body.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {
namespace {


TruthState swinging_state(double l) {
  TruthState x;
  x.load_position = Vec3(0.3, -0.2, 1.0);
  x.load_velocity = Vec3(0.4, 0.1, -0.3);
  x.cable = l * Vec3(0.3, -0.4, 1.0).normalized();
  x.cable_rate = Vec3(1.2, 0.7, -0.5);
  x.cable_rate -= x.cable_rate.dot(x.cable) / (l * l) * x.cable;
  x.attitude = quat_from_zyx(0.2, -0.1, 0.7);
  x.body_rate = Vec3(0.5, -0.3, 0.8);
  return x;
}

// Fits theta[k+1] = alpha theta[k] + beta u[k] by least squares and returns the continuous
// first-order model (2.9) d theta/dt = A theta + B u (the seed identified A_h, B_h the same way, from
// sampled attitude data with the delay absorbed into the first-order response).
void fit_first_order(const std::vector<double>& theta, const std::vector<double>& u, double dt, double& A,
                     double& B) {
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k + 1 < theta.size(); ++k) {
    const Eigen::Vector2d phi(theta[k], u[k]);
    H += phi * phi.transpose();
    g += phi * theta[k + 1];
  }
  const Eigen::Vector2d ab = H.ldlt().solve(g);
  A = std::log(ab[0]) / dt;
  B = A * ab[1] / (ab[0] - 1.0);
}

// Closed-loop roll~ response of the full truth model (hovering, load attached) to a setpoint
// sequence roll_des(t) issued at 100 Hz; returns roll~ sampled every `sample_dt` (a multiple of the
// truth step) and, in u, the setpoint issued last at each sample.
std::vector<double> roll_response(const SimulationSettings& s, double duration, double (*roll_des)(double),
                                  double sample_dt, std::vector<double>& u) {
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, s);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 1), TruthParams{}.cable_length), truth.hover_setpoint());
  const int per_cmd = static_cast<int>(std::lround(0.01 / truth.dt()));
  const int per_sample = static_cast<int>(std::lround(sample_dt / truth.dt()));
  const long n = std::lround(duration / truth.dt());
  std::vector<double> theta;
  u.clear();
  AttitudeSetpoint sp = truth.hover_setpoint();
  for (long k = 0; k < n; ++k) {
    const double t = truth.time();
    if (k % per_cmd == 0) {
      sp.roll = roll_des(t);
      truth.command(t, sp);
    }
    if (k % per_sample == 0) {
      double r, p;
      tilt_from_attitude(truth.state().attitude, r, p);
      theta.push_back(r);
      u.push_back(sp.roll);
    }
    truth.step();
  }
  return theta;
}

double step_01(double t) { return t >= 0.0 ? 0.1 : 0.0; }
double multisine(double t) {
  // Circular-trajectory-like excitation (periods 5, 2 and 0.8 s), as in the seed's identification.
  return 0.08 * std::sin(2 * kPi * t / 5.0) + 0.05 * std::sin(2 * kPi * t / 2.0) + 0.03 * std::sin(2 * kPi * t / 0.8);
}

// ---------------------------------------------------------------- (a) energy

TEST(TruthDynamics, EnergyConservedWithoutThrust) {
  TruthParams p;
  SlungDynamics dyn(p);
  TruthVector x = pack(swinging_state(p.cable_length));
  const double e0 = dyn.energy(unpack(x));
  const Actuation u;  // thrust 0, no moments
  const double h = 1e-3;
  double max_rel = 0.0;
  for (int k = 0; k < 5000; ++k) {  // 5 s of free fall with a swinging cable and tumbling body
    dyn.step(x, u, {}, h);
    max_rel = std::max(max_rel, std::abs(dyn.energy(unpack(x)) - e0) / std::abs(e0));
  }
  EXPECT_LT(max_rel, 1e-9);
  // The relative motion really swung (the cable turned through a large angle).
  EXPECT_GT((unpack(x).cable.normalized() - swinging_state(p.cable_length).cable.normalized()).norm(), 0.5);
}

TEST(TruthDynamics, EnergyBalanceUnderThrustEqualsThrustWork) {
  // dE/dt = f R e3 . v_M (thrust acts at the vehicle CoM; the cable does no net work).
  TruthParams p;
  SlungDynamics dyn(p);
  TruthVector x = pack(swinging_state(p.cable_length));
  Actuation u;
  u.thrust = 20.0;
  u.moment = Vec3(0.01, -0.02, 0.005);
  const double h = 1e-3;
  const double e0 = dyn.energy(unpack(x));
  double work = 0.0;
  auto power = [&](const TruthVector& v) {
    const TruthState s = unpack(v);
    return MultirotorBody::thrust_vector(s.attitude, u.thrust).dot(s.vehicle_velocity()) +
           u.moment.dot(s.body_rate);
  };
  for (int k = 0; k < 2000; ++k) {
    TruthVector xn = x;
    dyn.step(xn, u, {}, h);
    TruthVector xm = x;
    dyn.step(xm, u, {}, 0.5 * h);
    work += h / 6.0 * (power(x) + 4.0 * power(xm) + power(xn));  // Simpson
    x = xn;
  }
  EXPECT_NEAR(dyn.energy(unpack(x)) - e0, work, 1e-6 * std::abs(work));
}

TEST(MultirotorBody, TorqueFreeRotationConservesAngularMomentum) {
  // Euler's equations + quaternion kinematics: R J Omega is constant in the world frame.
  TruthParams p;
  p.inertia = Vec3(0.03, 0.045, 0.07);
  SlungDynamics dyn(p);
  TruthState s = swinging_state(p.cable_length);
  s.body_rate = Vec3(2.0, -1.0, 3.0);
  TruthVector x = pack(s);
  const Vec3 L0 = s.attitude.toRotationMatrix() * p.inertia.cwiseProduct(s.body_rate);
  for (int k = 0; k < 4000; ++k) dyn.step(x, Actuation{}, {}, 1e-3);
  const TruthState e = unpack(x);
  const Vec3 L = e.attitude.toRotationMatrix() * p.inertia.cwiseProduct(e.body_rate);
  EXPECT_LT((L - L0).norm(), 1e-9 * L0.norm());
  EXPECT_NEAR(e.attitude.norm(), 1.0, 1e-15);
}

TEST(MultirotorBody, FreeBodyDerivative) {
  const MultirotorBody body(2.0, Vec3(0.03, 0.03, 0.05), 9.81);
  RigidBodyState x;
  x.velocity = Vec3(1, 2, 3);
  x.attitude = quat_from_zyx(0.0, 0.3, 0.0);
  x.body_rate = Vec3(0, 0, 1.0);
  Actuation u;
  u.thrust = 30.0;
  u.moment = Vec3(0.01, 0.0, 0.0);
  const RigidBodyDerivative d = body.derivative(x, u, Vec3(0.4, 0, 0));
  EXPECT_EQ(d.velocity, x.velocity);
  EXPECT_LT((d.acceleration - Vec3((30.0 * std::sin(0.3) + 0.4) / 2.0, 0, 30.0 * std::cos(0.3) / 2.0 - 9.81)).norm(),
            1e-12);
  EXPECT_LT((d.angular_acceleration - Vec3(0.01 / 0.03, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(d.attitude_rate.dot(Vec4(x.attitude.w(), x.attitude.x(), x.attitude.y(), x.attitude.z())), 0.0, 1e-15);
  EXPECT_THROW(MultirotorBody(0.0, Vec3::Ones(), 9.81), InvalidInput);
}

// ---------------------------------------------------------------- (b) momentum

TEST(TruthDynamics, MomentumGrowsAsThrustImpulse) {
  TruthParams p;
  p.gravity = 0.0;
  SlungDynamics dyn(p);
  TruthState s0 = swinging_state(p.cable_length);
  s0.body_rate.setZero();  // fixed attitude
  TruthVector x = pack(s0);
  Actuation u;
  u.thrust = 17.0;
  const Vec3 F = MultirotorBody::thrust_vector(s0.attitude, u.thrust);
  const Vec3 P0 = dyn.momentum(s0);
  const double h = 1e-3;
  double max_err = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    dyn.step(x, u, {}, h);
    max_err = std::max(max_err, (dyn.momentum(unpack(x)) - (P0 + F * (k * h))).norm());
  }
  EXPECT_LT(max_err, 1e-9 * (P0.norm() + F.norm() * 3.0));
  EXPECT_NEAR(unpack(x).attitude.angularDistance(s0.attitude), 0.0, 1e-12);
}

TEST(TruthDynamics, MomentumConstantWithoutThrust) {
  TruthParams p;
  p.gravity = 0.0;
  SlungDynamics dyn(p);
  const TruthState s0 = swinging_state(p.cable_length);
  TruthVector x = pack(s0);
  const Vec3 P0 = dyn.momentum(s0);
  for (int k = 0; k < 3000; ++k) dyn.step(x, Actuation{}, {}, 1e-3);
  EXPECT_LT((dyn.momentum(unpack(x)) - P0).norm(), 1e-12 * (1.0 + P0.norm()));
}

TEST(TruthDynamics, ExternalForcesEnterMomentum) {
  TruthParams p;
  p.gravity = 0.0;
  SlungDynamics dyn(p);
  const TruthState s0 = swinging_state(p.cable_length);
  TruthVector x = pack(s0);
  ExternalForces ext;
  ext.vehicle = Vec3(0.3, -0.1, 0.2);
  ext.load = Vec3(-0.05, 0.2, 0.0);
  for (int k = 0; k < 1000; ++k) dyn.step(x, Actuation{}, ext, 1e-3);
  const Vec3 expected = dyn.momentum(s0) + (ext.vehicle + ext.load) * 1.0;
  EXPECT_LT((dyn.momentum(unpack(x)) - expected).norm(), 1e-10);
}

// ---------------------------------------------------------------- Newton's laws, seed (2.1)

TEST(TruthDynamics, SatisfiesNewtonOnEachBodyAndSeedEquation) {
  // Independent check of the derivation: finite-difference accelerations of the load and of the
  // vehicle must equal (forces)/mass with the reported tension, and w' equals seed (2.1) line 4.
  TruthParams p;
  SlungDynamics dyn(p);
  const TruthState s = swinging_state(p.cable_length);
  Actuation u;
  u.thrust = 28.0;
  const double h = 1e-4;
  TruthVector xp = pack(s), xm = pack(s);
  dyn.step(xp, u, {}, h);
  dyn.step(xm, u, {}, -h);
  const TruthState sp = unpack(xp), sm = unpack(xm);
  const Vec3 aL = (sp.load_velocity - sm.load_velocity) / (2 * h);
  const Vec3 aM = (sp.vehicle_velocity() - sm.vehicle_velocity()) / (2 * h);
  const double T = dyn.tension(s, u);
  const Vec3 e3 = Vec3::UnitZ();
  const Vec3 cable_dir = s.cable / p.cable_length;
  EXPECT_LT((p.mass_load * aL - (T * cable_dir - p.mass_load * p.gravity * e3)).norm(), 1e-6);
  EXPECT_LT((p.mass_vehicle * aM -
             (MultirotorBody::thrust_vector(s.attitude, u.thrust) - T * cable_dir - p.mass_vehicle * p.gravity * e3))
                .norm(),
            1e-6);
  TruthVector xd;
  dyn.derivative(pack(s), u, {}, xd);
  const Vec3 wdot_seed = s.cable.cross(MultirotorBody::thrust_vector(s.attitude, u.thrust)) /
                         (p.mass_vehicle * p.cable_length * p.cable_length);
  EXPECT_LT((xd.segment<3>(TruthIdx::w) - wdot_seed).norm(), 1e-12);
  EXPECT_NEAR(xd.segment<3>(TruthIdx::w).dot(s.cable), 0.0, 1e-12);
}

// ---------------------------------------------------------------- (c) hover

TEST(TruthDynamics, HoverHoldsRestAndTensionIsLoadWeight) {
  TruthParams p;
  SlungDynamics dyn(p);
  const TruthState s0 = TruthState::at_rest(Vec3(1, 2, 3), p.cable_length, 0.4);
  TruthVector x = pack(s0);
  Actuation u;
  u.thrust = (p.mass_vehicle + p.mass_load) * p.gravity;
  EXPECT_NEAR(dyn.tension(s0, u), p.mass_load * p.gravity, 1e-12);
  for (int k = 0; k < 5000; ++k) dyn.step(x, u, {}, 1e-3);
  const TruthState s = unpack(x);
  EXPECT_LT((s.load_position - s0.load_position).norm(), 1e-9);
  EXPECT_LT(s.load_velocity.norm(), 1e-9);
  EXPECT_LT((s.cable - s0.cable).norm(), 1e-9);
  EXPECT_NEAR(dyn.tension(s, u), p.mass_load * p.gravity, 1e-9);
}

TEST(SlungTruthModel, ClosedLoopHoverHoldsRest) {
  SimulationSettings set;
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
  const TruthState s0 = TruthState::at_rest(Vec3(0, 0, 2), truth.params().cable_length, -0.3);
  truth.reset(s0, truth.hover_setpoint(-0.3));
  TruthStepInfo info;
  for (int k = 0; k < 3000; ++k) {
    if (k % 10 == 0) truth.command(truth.time(), truth.hover_setpoint(-0.3));
    info = truth.step();
  }
  EXPECT_NEAR(truth.time(), 3.0, 1e-12);
  EXPECT_LT((truth.state().load_position - s0.load_position).norm(), 1e-9);
  EXPECT_LT(truth.state().body_rate.norm(), 1e-9);
  EXPECT_NEAR(info.tension, truth.params().mass_load * truth.params().gravity, 1e-9);
  EXPECT_NEAR(info.min_tension, truth.params().mass_load * truth.params().gravity, 1e-9);
  EXPECT_LT((info.tension_force - Vec3(0, 0, truth.params().mass_load * truth.params().gravity)).norm(), 1e-9);
}

TEST(SlungTruthModel, FreeFallingLoadReportsSlack) {
  // Zero thrust: vehicle and load both fall at g and T = 0. A downward push on the vehicle makes it
  // fall faster than the load, which a taut cable could only prevent by pushing: T < 0 (slack).
  SimulationSettings set;
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
  AttitudeSetpoint off;
  truth.reset(TruthState::at_rest(Vec3(0, 0, 5), truth.params().cable_length), off);
  ExternalForces ext;
  ext.vehicle = Vec3(0, 0, -5.0);
  const TruthStepInfo info = truth.step(ext);
  EXPECT_LT(info.tension, 0.0);
  EXPECT_LT(info.min_tension, 0.0);
}

// ---------------------------------------------------------------- (d) attitude response

TEST(AttitudeController, StepResponseMatchesFirstOrderModel) {
  // 0.1 rad roll step with the default 20 ms setpoint delay, 500 Hz controller, 1 kHz truth.
  // A first-order model absorbs the delay into its time constant (seed Section 2.1.2), so tau is
  // identified by the area method (mean residence time, tau = int (1 - theta/theta_ss) dt, the
  // first-order fit that preserves the response's first moment) and checked against the 63 % rise.
  SimulationSettings set;
  const double dt = 1e-3;
  std::vector<double> u;
  const std::vector<double> theta = roll_response(set, 2.0, step_01, dt, u);
  const double theta_ss = theta.back();
  double tau_area = 0.0;
  for (double th : theta) tau_area += (1.0 - th / theta_ss) * dt;
  double t63 = 0.0;
  for (std::size_t k = 1; k < theta.size(); ++k)
    if (theta[k] >= 0.632 * theta_ss) {
      t63 = (k - 1 + (0.632 * theta_ss - theta[k - 1]) / (theta[k] - theta[k - 1])) * dt;
      break;
    }
  const double gain = theta_ss / 0.1;
  const double tau_seed = 1.0 / 7.904, gain_seed = 7.979 / 7.904;
  double A, B;  // one-step least squares on the step (biased towards slow by the pure delay)
  std::vector<double> u100;
  const std::vector<double> theta100 = roll_response(set, 1.5, step_01, 0.01, u100);
  fit_first_order(theta100, u100, 0.01, A, B);
  std::printf("[identified] step: tau_area = %.4f s  t63 = %.4f s  (seed 1/7.904 = %.4f s)  gain = %.4f (seed %.4f);"
              " least squares A = %.3f B = %.3f\n",
              tau_area, t63, tau_seed, gain, gain_seed, A, B);
  EXPECT_NEAR(tau_area, tau_seed, 0.3 * tau_seed);
  EXPECT_NEAR(t63, tau_seed, 0.3 * tau_seed);
  EXPECT_NEAR(-1.0 / A, tau_seed, 0.3 * tau_seed);
  EXPECT_NEAR(gain, gain_seed, 0.02);
  EXPECT_LT(*std::max_element(theta.begin(), theta.end()), 0.1 * 1.05);  // no big overshoot
}

TEST(AttitudeController, MultisineResponseTrackedByFirstOrderModel) {
  // Open-loop simulation of (2.9) with the seed's A_h, B_h against the truth roll~ response.
  SimulationSettings set;
  std::vector<double> u;
  const std::vector<double> theta = roll_response(set, 10.0, multisine, 0.01, u);
  const double A = -7.904, B = 7.979, dt = 0.01;
  double th = 0.0, sq = 0.0, sq_ref = 0.0;
  for (std::size_t k = 0; k < theta.size(); ++k) {
    sq += (th - theta[k]) * (th - theta[k]);
    sq_ref += theta[k] * theta[k];
    th = std::exp(A * dt) * th + (std::exp(A * dt) - 1.0) / A * B * u[k];  // exact ZOH discretization
  }
  const double rmse = std::sqrt(sq / theta.size()), rms = std::sqrt(sq_ref / theta.size());
  double Af, Bf;
  fit_first_order(theta, u, dt, Af, Bf);
  std::printf("[identified] multisine: A = %.3f  B = %.3f; open-loop (2.9) RMSE %.3f deg (signal RMS %.2f deg)\n",
              Af, Bf, rmse * 180 / kPi, rms * 180 / kPi);
  EXPECT_LT(rmse, 0.1 * rms);
}

TEST(AttitudeController, MomentSaturates) {
  AttitudeControllerParams p;
  AttitudeController c(p, Vec3(0.03, 0.03, 0.05), 500.0);
  AttitudeSetpoint sp;
  sp.roll = 1.0;
  sp.yaw = -2.0;
  const Actuation a = c.update(sp, Quat::Identity(), Vec3::Zero());
  EXPECT_DOUBLE_EQ(a.moment.x(), p.max_moment.x());
  EXPECT_DOUBLE_EQ(std::abs(a.moment.z()), std::min(p.max_moment.z(), 0.05 * p.rate_p.z() * p.max_rate.z()));
  EXPECT_LT(a.moment.z(), 0.0);
}

TEST(AttitudeController, YawStepConverges) {
  SimulationSettings set;
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 1), truth.params().cable_length), truth.hover_setpoint());
  truth.command(0.0, truth.hover_setpoint(0.5));
  for (int k = 0; k < 3000; ++k) truth.step();
  EXPECT_NEAR(zyx_from_quat(truth.state().attitude).z(), 0.5, 1e-4);
}

TEST(AttitudeController, ThrustLimitsApplied) {
  AttitudeControllerParams p;
  p.thrust_min = 2.0;
  p.thrust_max = 40.0;
  AttitudeController c(p, Vec3(0.03, 0.03, 0.05), 500.0);
  AttitudeSetpoint sp;
  sp.thrust = 100.0;
  EXPECT_DOUBLE_EQ(c.update(sp, Quat::Identity(), Vec3::Zero()).thrust, 40.0);
  sp.thrust = -1.0;
  EXPECT_DOUBLE_EQ(c.update(sp, Quat::Identity(), Vec3::Zero()).thrust, 2.0);
}

TEST(AttitudeController, TiltStepIndependentOfYaw) {
  // A yaw-compensated tilt step through setpoint_from_tilt gives the same roll~/pitch~ response at
  // any heading (the planning model (2.9) has no yaw).
  SimulationSettings set;
  auto run = [&](double yaw, std::vector<Vec3>& out) {
    SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
    truth.reset(TruthState::at_rest(Vec3(0, 0, 1), truth.params().cable_length, yaw), truth.hover_setpoint(yaw));
    truth.command(0.0, setpoint_from_tilt(truth.hover_setpoint().thrust, 0.1, -0.05, yaw));
    for (int k = 0; k < 800; ++k) {
      truth.step();
      double r, p;
      tilt_from_attitude(truth.state().attitude, r, p);
      out.push_back(Vec3(r, p, zyx_from_quat(truth.state().attitude).z()));
    }
  };
  std::vector<Vec3> a, b;
  run(0.0, a);
  run(1.3, b);
  double max_diff = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) max_diff = std::max(max_diff, (a[k] - b[k]).head<2>().norm());
  EXPECT_LT(max_diff, 2e-3);
  EXPECT_NEAR(b.back().x(), 0.1, 1e-3);
  EXPECT_NEAR(b.back().y(), -0.05, 1e-3);
  EXPECT_NEAR(b.back().z(), 1.3, 1e-3);
}

TEST(FlightController, ZeroOrderHoldAtAttitudeRate) {
  SimulationSettings set;  // 1 kHz truth, 500 Hz controller
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 1), truth.params().cable_length), truth.hover_setpoint());
  AttitudeSetpoint sp = truth.hover_setpoint();
  sp.roll = 0.2;
  truth.command(0.0, sp);
  Vec3 held = Vec3::Zero();
  int updates = 0;
  for (int k = 0; k < 100; ++k) {
    const TruthStepInfo info = truth.step();
    EXPECT_EQ(info.controller_updated, k % 2 == 0) << k;
    if (info.controller_updated) {
      ++updates;
      held = info.actuation.moment;
    } else {
      EXPECT_EQ(info.actuation.moment, held);
    }
  }
  EXPECT_EQ(updates, 50);
  // Non-commensurate rates: 300 Hz controller on the 1 kHz truth runs 300 times per second.
  set.attitude_rate = 300.0;
  SlungTruthModel t2(TruthParams{}, AttitudeControllerParams{}, set);
  t2.reset(TruthState::at_rest(Vec3(0, 0, 1), t2.params().cable_length), t2.hover_setpoint());
  updates = 0;
  for (int k = 0; k < 1000; ++k) updates += t2.step().controller_updated ? 1 : 0;
  EXPECT_EQ(updates, 300);
}

TEST(TruthDynamics, Rk4ConvergesAtFourthOrder) {
  TruthParams p;
  SlungDynamics dyn(p);
  Actuation u;
  u.thrust = 30.0;
  u.moment = Vec3(0.02, -0.01, 0.003);
  auto run = [&](double h) {
    TruthVector x = pack(swinging_state(p.cable_length));
    const int n = static_cast<int>(std::lround(0.5 / h));
    for (int k = 0; k < n; ++k) dyn.step(x, u, {}, h);
    return x;
  };
  const TruthVector ref = run(1.25e-4);
  const double e1 = (run(4e-3) - ref).norm(), e2 = (run(2e-3) - ref).norm();
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.5);
  EXPECT_LT((run(1e-3) - ref).norm(), 1e-8);
}

// ---------------------------------------------------------------- (e) delay line

TEST(SetpointDelay, DelaysExactly) {
  SetpointDelay d(0.02);
  AttitudeSetpoint init;
  init.thrust = -1.0;
  d.reset(init);
  // Commands at 100 Hz carrying their own issue time, read at 1 kHz.
  int next = 0;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * 1e-3;
    while (next * 0.01 <= t + 1e-12) {
      AttitudeSetpoint sp;
      sp.thrust = next * 0.01;
      d.push(next * 0.01, sp);
      ++next;
    }
    const double got = d.at(t).thrust;
    if (t < 0.02 - 1e-12) {
      EXPECT_EQ(got, -1.0) << "t = " << t;
    } else {
      const double expected = std::floor((t - 0.02) / 0.01 + 1e-9) * 0.01;
      EXPECT_NEAR(got, expected, 1e-12) << "t = " << t;
    }
  }
  EXPECT_LE(d.size(), 3u);
}

TEST(SetpointDelay, ZeroDelayPassesThrough) {
  SetpointDelay d(0.0);
  d.reset(AttitudeSetpoint{});
  AttitudeSetpoint sp;
  sp.roll = 0.3;
  d.push(0.123, sp);
  EXPECT_EQ(d.at(0.1229).roll, 0.0);
  EXPECT_EQ(d.at(0.123).roll, 0.3);
}

TEST(SlungTruthModel, ControllerSeesSetpointAfterDelay) {
  SimulationSettings set;
  set.setpoint_delay = 0.03;
  SlungTruthModel truth(TruthParams{}, AttitudeControllerParams{}, set);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 1), truth.params().cable_length), truth.hover_setpoint());
  AttitudeSetpoint sp = truth.hover_setpoint();
  sp.thrust += 3.0;
  truth.command(0.0, sp);
  for (int k = 0; k < 60; ++k) {
    const double t = truth.time();
    const TruthStepInfo info = truth.step();
    if (t < 0.03 - 1e-9)
      EXPECT_DOUBLE_EQ(info.actuation.thrust, truth.hover_setpoint().thrust) << t;
    else
      EXPECT_DOUBLE_EQ(info.actuation.thrust, sp.thrust) << t;
  }
}

// ---------------------------------------------------------------- (f) reproducibility

TEST(Disturbance, SameSeedSameSequenceDifferentSeedDifferent) {
  SimulationSettings s;
  s.wind_mean = {0.5, -0.2, 0.0};
  s.wind_gust_std = 0.8;
  s.wind_gust_tau = 0.5;
  WindModel w1(s, 42), w2(s, 42), w3(s, 43);
  SensorModel n1(s, 42), n2(s, 42), n3(s, 43);
  const TruthState x = swinging_state(1.2);
  bool wind_differs = false, noise_differs = false;
  for (int k = 0; k < 200; ++k) {
    const Vec3 a = w1.advance(1e-3), b = w2.advance(1e-3), c = w3.advance(1e-3);
    EXPECT_EQ(a, b);
    wind_differs |= (a - c).norm() > 1e-6;
    const model::State ma = n1.measure(x), mb = n2.measure(x), mc = n3.measure(x);
    EXPECT_EQ(ma, mb);
    noise_differs |= (ma - mc).norm() > 1e-6;
  }
  EXPECT_TRUE(wind_differs);
  EXPECT_TRUE(noise_differs);
}

TEST(Disturbance, RngIsPlatformIndependentAndNormal) {
  Rng r(7);
  Rng r2(7);
  Rng other_stream(7, 1);
  EXPECT_EQ(r.uniform(), r2.uniform());
  EXPECT_NE(r2.uniform(), other_stream.uniform());
  Rng g(123);
  double m = 0.0, v = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double z = g.normal();
    m += z;
    v += z * z;
  }
  m /= n;
  v = v / n - m * m;
  EXPECT_NEAR(m, 0.0, 0.01);
  EXPECT_NEAR(v, 1.0, 0.02);
}

TEST(Disturbance, WindGustHasRequestedStatistics) {
  SimulationSettings s;
  s.wind_mean = {1.0, 0.0, -0.5};
  s.wind_gust_std = 0.6;
  s.wind_gust_tau = 0.2;
  WindModel w(s, 9);
  const double dt = 0.01;
  const int n = 200000;
  double sum = 0.0, sq = 0.0, lag = 0.0;
  double prev = w.gust().x();
  for (int i = 0; i < n; ++i) {
    const double g = w.advance(dt).x() - 1.0;
    sum += g;
    sq += g * g;
    lag += g * prev;
    prev = g;
  }
  const double var = sq / n;
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(std::sqrt(var), 0.6, 0.03);
  EXPECT_NEAR(lag / n / var, std::exp(-dt / 0.2), 0.01);
  EXPECT_NEAR(w.force().z() - w.gust().z(), -0.5, 1e-12);
}

TEST(Disturbance, ZeroGustIsMeanOnly) {
  SimulationSettings s;
  s.wind_mean = {0.2, 0.3, 0.4};
  WindModel w(s, 1);
  EXPECT_EQ(w.advance(0.001), Vec3(0.2, 0.3, 0.4));
}

TEST(Disturbance, MassMismatchScalesBothMasses) {
  TruthParams p;
  const TruthParams q = with_mass_mismatch(p, 0.1);
  EXPECT_DOUBLE_EQ(q.mass_vehicle, p.mass_vehicle * 1.1);
  EXPECT_DOUBLE_EQ(q.mass_load, p.mass_load * 1.1);
  Scenario sc;
  sc.simulation.mass_mismatch = -0.05;
  EXPECT_DOUBLE_EQ(TruthParams::from(sc).mass_vehicle, sc.vehicle.mass * 0.95);
  EXPECT_DOUBLE_EQ(TruthParams::from(sc, false).mass_load, sc.load.mass);
  EXPECT_THROW(with_mass_mismatch(p, -1.0), InvalidInput);
}

// ---------------------------------------------------------------- (g) measurement

TEST(SensorModel, MeasuredStateKeepsCableConstraints) {
  SimulationSettings s;
  s.noise_cable_angle = 0.05;  // exaggerated
  s.noise_cable_rate = 0.5;
  SensorModel sensor(s, 3);
  const TruthState x = swinging_state(1.2);
  const model::State exact = to_model_state(x);
  double sum_angle2 = 0.0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const model::State m = sensor.measure(x);
    const Vec3 q = m.segment<3>(model::Idx::q), w = m.segment<3>(model::Idx::w);
    EXPECT_NEAR(q.norm(), 1.2, 1e-12);
    EXPECT_NEAR(w.dot(q), 0.0, 1e-12);
    const double ang = std::acos(std::clamp(q.normalized().dot(x.cable.normalized()), -1.0, 1.0));
    sum_angle2 += ang * ang;
    EXPECT_LT((m - exact).lpNorm<Eigen::Infinity>(), 3.0);
  }
  // Angle error of a 2-D isotropic rotation vector: E[angle^2] = 2 sigma^2.
  EXPECT_NEAR(std::sqrt(sum_angle2 / n), std::sqrt(2.0) * 0.05, 0.005);
}

TEST(SensorModel, NoiseFreeMeasurementIsExact) {
  SimulationSettings s;
  s.noise_position = s.noise_velocity = s.noise_attitude = s.noise_cable_angle = s.noise_cable_rate = 0.0;
  SensorModel sensor(s, 3);
  const TruthState x = swinging_state(1.2);
  const model::State m = sensor.measure(x);
  EXPECT_LT((m - to_model_state(x)).norm(), 1e-14);
  // roll~ = -asin(n_y), pitch~ = atan2(n_x, n_z).
  const Vec3 n = MultirotorBody::body_z(x.attitude);
  EXPECT_NEAR(m[model::Idx::roll], -std::asin(n.y()), 1e-14);
  EXPECT_NEAR(m[model::Idx::pitch], std::atan2(n.x(), n.z()), 1e-14);
  EXPECT_THROW(SensorModel([] { SimulationSettings b; b.noise_position = -1; return b; }(), 1), InvalidInput);
}

TEST(SensorModel, ModelStateRoundTrip) {
  const TruthState x = swinging_state(1.2);
  const double yaw = zyx_from_quat(x.attitude).z();
  const TruthState y = from_model_state(to_model_state(x), yaw, 1.2);
  EXPECT_LT((y.cable - x.cable).norm(), 1e-14);
  EXPECT_LT((y.cable_rate - x.cable_rate).norm(), 1e-14);
  EXPECT_NEAR(y.attitude.angularDistance(x.attitude), 0.0, 1e-12);
}

// ---------------------------------------------------------------- (h) yaw compensation

TEST(YawCompensation, TiltHelperRoundTrips) {
  for (double yaw : {-3.0, -1.2, 0.0, 0.4, 1.57, 2.9})
    for (double rt : {-0.5, -0.1, 0.0, 0.2, 0.6})
      for (double pt : {-0.6, 0.0, 0.15, 0.5}) {
        double roll, pitch;
        zyx_from_tilt(rt, pt, yaw, roll, pitch);
        const Quat a = quat_from_zyx(roll, pitch, yaw);
        // R e3 equals R_y(pitch~) R_x(roll~) e3 ...
        EXPECT_LT((MultirotorBody::body_z(a) - tilt_direction(rt, pt)).norm(), 1e-14);
        // ... and the tilt of the resulting attitude is (roll~, pitch~) again.
        double r2, p2;
        tilt_from_attitude(a, r2, p2);
        EXPECT_NEAR(r2, rt, 1e-13);
        EXPECT_NEAR(p2, pt, 1e-13);
        const AttitudeSetpoint sp = setpoint_from_tilt(10.0, rt, pt, yaw);
        EXPECT_EQ(sp.yaw, yaw);
        EXPECT_EQ(sp.roll, roll);
      }
  // At zero yaw the yaw-compensated angles are the ZYX ones.
  double roll, pitch;
  zyx_from_tilt(0.3, -0.2, 0.0, roll, pitch);
  EXPECT_NEAR(roll, 0.3, 1e-15);
  EXPECT_NEAR(pitch, -0.2, 1e-15);
}

TEST(YawCompensation, EulerQuaternionRoundTrip) {
  const Vec3 e(0.3, -0.4, 2.5);
  const Vec3 back = zyx_from_quat(quat_from_zyx(e.x(), e.y(), e.z()));
  EXPECT_LT((back - e).norm(), 1e-13);
  const Mat3 R = (Eigen::AngleAxisd(e.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(e.y(), Vec3::UnitY()) *
                  Eigen::AngleAxisd(e.x(), Vec3::UnitX()))
                     .toRotationMatrix();
  EXPECT_LT((quat_from_zyx(e.x(), e.y(), e.z()).toRotationMatrix() - R).norm(), 1e-14);
}

// ---------------------------------------------------------------- bad input

TEST(SlungTruthModel, RejectsBadSettingsNamingTheField) {
  SimulationSettings s;
  s.truth_rate = 500.0;
  try {
    SlungTruthModel m(TruthParams{}, AttitudeControllerParams{}, s);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "simulation.truth_rate");
  }
  s = SimulationSettings{};
  s.attitude_rate = 100.0;
  try {
    SlungTruthModel m(TruthParams{}, AttitudeControllerParams{}, s);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "simulation.attitude_rate");
  }
  s = SimulationSettings{};
  s.setpoint_delay = -0.01;
  EXPECT_THROW(SlungTruthModel(TruthParams{}, AttitudeControllerParams{}, s), InvalidInput);
  TruthParams p;
  p.mass_load = 0.0;
  try {
    SlungDynamics d(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "load.mass");
  }
  p = TruthParams{};
  p.inertia.y() = -1.0;
  try {
    SlungDynamics d(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "vehicle.inertia[1]");
  }
}

TEST(SlungTruthModel, FromScenarioUsesTrueMassesAndThrustLimits) {
  Scenario sc;
  sc.simulation.mass_mismatch = 0.1;
  sc.vehicle.thrust_max = 30.0;
  SlungTruthModel m = SlungTruthModel::from(sc);
  EXPECT_DOUBLE_EQ(m.params().mass_vehicle, sc.vehicle.mass * 1.1);
  AttitudeSetpoint sp;
  sp.thrust = 50.0;
  m.reset(TruthState::at_rest(Vec3(0, 0, 1), sc.cable.length), sp);
  EXPECT_DOUBLE_EQ(m.step().actuation.thrust, 30.0);
}

// ---------------------------------------------------------------- elastic cable (slung simulate)

ElasticSlungTruthModel elastic_model(const SimulationSettings& set) {
  const TruthParams p;
  const double mu = p.mass_load * p.mass_vehicle / (p.mass_load + p.mass_vehicle);
  return ElasticSlungTruthModel(p, cable_from_static_stretch(p.cable_length, p.mass_load * p.gravity, mu, 1e-3, 1.0),
                                AttitudeControllerParams{}, set);
}

TEST(ElasticSlungTruthModel, HoverHoldsRestWithTheStaticStretch) {
  SimulationSettings set;
  ElasticSlungTruthModel truth = elastic_model(set);
  const TruthState s0 = TruthState::at_rest(Vec3(0, 0, 2), truth.params().cable_length);
  truth.reset(s0, truth.hover_setpoint());
  TruthStepInfo info;
  for (int k = 0; k < 3000; ++k) {
    if (k % 10 == 0) truth.command(truth.time(), truth.hover_setpoint());
    info = truth.step();
  }
  // The cable is built so that the load's weight stretches it to exactly the nominal length.
  EXPECT_LT((truth.state().load_position - s0.load_position).norm(), 1e-6);
  EXPECT_NEAR(truth.state().cable.norm(), truth.params().cable_length, 1e-6);
  EXPECT_NEAR(info.tension, truth.params().mass_load * truth.params().gravity, 1e-4);
  EXPECT_NEAR(truth.tension(), truth.params().mass_load * truth.params().gravity, 1e-4);
}

// A taut-cable maneuver: the elastic and the rigid truth models agree to millimetres (the cable
// stretches by about 1 mm under the load's weight).
TEST(ElasticSlungTruthModel, AgreesWithTheRigidCableWhileTaut) {
  SimulationSettings set;
  ElasticSlungTruthModel elastic = elastic_model(set);
  SlungTruthModel rigid(TruthParams{}, AttitudeControllerParams{}, set);
  const TruthState s0 = TruthState::at_rest(Vec3(0, 0, 2), TruthParams{}.cable_length);
  elastic.reset(s0, elastic.hover_setpoint());
  rigid.reset(s0, rigid.hover_setpoint());
  double min_tension = 1e9;
  for (int k = 0; k < 2000; ++k) {
    if (k % 10 == 0) {
      const double t = 0.001 * k;
      const AttitudeSetpoint sp = setpoint_from_tilt(26.0 + 2.0 * std::sin(3 * t), 0.15 * std::sin(2 * t), 0.1, 0.0);
      elastic.command(elastic.time(), sp);
      rigid.command(rigid.time(), sp);
    }
    min_tension = std::min(min_tension, elastic.step().min_tension);
    rigid.step();
  }
  EXPECT_GT(min_tension, 0.0);
  EXPECT_LT((elastic.state().load_position - rigid.state().load_position).norm(), 5e-3);
  EXPECT_LT((elastic.state().vehicle_position() - rigid.state().vehicle_position()).norm(), 5e-3);
}

// Thrust off for 0.2 s with a downward push on the vehicle: the cable goes slack (signed tension
// < 0), the load flies free, and when the thrust returns the cable catches it again: taut, finite,
// the load hanging about a cable length below the vehicle.
TEST(ElasticSlungTruthModel, SlackIsSimulatedAndTheCableCatchesTheLoad) {
  SimulationSettings set;
  ElasticSlungTruthModel truth = elastic_model(set);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 5), truth.params().cable_length), truth.hover_setpoint());
  AttitudeSetpoint off;
  truth.command(truth.time(), off);
  bool went_slack = false;
  ExternalForces push;
  push.vehicle = Vec3(0, 0, -8.0);
  for (int k = 0; k < 220; ++k) went_slack |= truth.step(push).min_tension < 0.0;
  EXPECT_TRUE(went_slack);
  EXPECT_LT(truth.state().cable.norm(), truth.cable().rest_length);
  for (int k = 0; k < 3000; ++k) {
    if (k % 10 == 0) truth.command(truth.time(), truth.hover_setpoint());
    truth.step();
  }
  EXPECT_TRUE(truth.state().load_position.allFinite());
  EXPECT_GT(truth.tension(), 0.0);
  EXPECT_NEAR(truth.state().cable.norm(), truth.params().cable_length, 0.02);
}

}  // namespace
}  // namespace slung::sim
