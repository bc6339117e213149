// Cross-checks of the truth model against the planning model (slung/model/first_order.hpp): the two
// are implemented independently, so agreement tests both derivations (docs/truth_model.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "slung/model/first_order.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {
namespace {


TEST(ReducedModel, TranslationalDynamicsAgreeWithFirstOrderModel) {
  // Same state, same thrust vector: the cable/load part of the 18-state truth derivative equals the
  // first-order model's (both are seed (2.1) without external forces).
  TruthParams p;
  SlungDynamics truth(p);
  model::FirstOrderParams mp;
  mp.mass_vehicle = p.mass_vehicle;
  mp.mass_load = p.mass_load;
  mp.cable_length = p.cable_length;
  mp.gravity = p.gravity;
  const model::SlungFirstOrder fo(mp);

  TruthState x;
  x.load_position = Vec3(0.5, -1.0, 2.0);
  x.load_velocity = Vec3(0.3, 0.2, -0.1);
  x.cable = p.cable_length * Vec3(-0.2, 0.35, 1.0).normalized();
  x.cable_rate = Vec3(0.4, -0.9, 0.3);
  x.cable_rate -= x.cable_rate.dot(x.cable) / (p.cable_length * p.cable_length) * x.cable;
  x.attitude = quat_from_zyx(0.15, -0.25, 0.8);
  Actuation u;
  u.thrust = 31.0;

  TruthVector xd;
  truth.derivative(pack(x), u, {}, xd);
  const model::State xm = to_model_state(x);
  model::State xmd;
  fo.dynamics(xm, model::Input(u.thrust, 0.0, 0.0), xmd);
  using model::Idx;
  EXPECT_LT((xd.segment<3>(TruthIdx::vL) - xmd.segment<3>(Idx::vL)).norm(), 1e-12);
  EXPECT_LT((xd.segment<3>(TruthIdx::w) - xmd.segment<3>(Idx::w)).norm(), 1e-12);
  EXPECT_LT((xd.segment<3>(TruthIdx::q) - xmd.segment<3>(Idx::q)).norm(), 1e-12);
  EXPECT_LT((xd.segment<3>(TruthIdx::xL) - xmd.segment<3>(Idx::xL)).norm(), 1e-12);
}

TEST(ReducedModel, OpenLoopFlightCloseToFirstOrderModel) {
  // The same input sequence u = [f, roll~_des, pitch~_des] at 100 Hz drives the first-order model
  // (RK4, 10 ms) and the truth model (1 kHz, flight controller with the default 20 ms delay).
  SimulationSettings set;
  TruthParams p;
  SlungTruthModel truth(p, AttitudeControllerParams{}, set);
  const double yaw = 0.6;  // the heading must not matter
  truth.reset(TruthState::at_rest(Vec3(0, 0, 2), p.cable_length, yaw), truth.hover_setpoint(yaw));
  model::FirstOrderParams mp;
  mp.mass_vehicle = p.mass_vehicle;
  mp.mass_load = p.mass_load;
  mp.cable_length = p.cable_length;
  mp.gravity = p.gravity;
  const model::SlungFirstOrder fo(mp);
  model::State xm = fo.rest_state(Vec3(0, 0, 2));

  const double dt = 0.01, duration = 3.0;
  const int per = static_cast<int>(std::lround(dt / truth.dt()));
  double max_pos = 0.0, max_tilt = 0.0, max_cable = 0.0;
  for (int k = 0; k < static_cast<int>(duration / dt); ++k) {
    const double t = k * dt;
    const model::Input u(fo.hover_input()[0] * (1.0 + 0.05 * std::sin(2 * kPi * t / 1.5)),
                         0.12 * std::sin(2 * kPi * t / 2.0), -0.08 * std::sin(2 * kPi * t / 3.0 + 0.4));
    truth.command(truth.time(), setpoint_from_tilt(u[0], u[1], u[2], yaw));
    for (int i = 0; i < per; ++i) truth.step();
    model::State next;
    fo.step(xm, u, dt, next);
    xm = next;
    const model::State xt = to_model_state(truth.state());
    max_pos = std::max(max_pos, (xt.segment<3>(model::Idx::xL) - xm.segment<3>(model::Idx::xL)).norm());
    max_tilt = std::max(max_tilt, (xt.segment<2>(model::Idx::roll) - xm.segment<2>(model::Idx::roll)).norm());
    max_cable = std::max(max_cable, std::acos(std::clamp(
        xt.segment<3>(model::Idx::q).normalized().dot(xm.segment<3>(model::Idx::q).normalized()), -1.0, 1.0)));
  }
  std::printf("[reduced model] 3 s open loop: max load position error %.3f m, max tilt error %.2f deg, "
              "max cable angle error %.2f deg\n",
              max_pos, max_tilt * 180 / kPi, max_cable * 180 / kPi);
  EXPECT_LT(max_tilt, 0.012);  // rad
  EXPECT_LT(max_cable, 0.02);  // rad
  EXPECT_LT(max_pos, 0.05);    // m, open loop over 3 s: errors integrate twice
}

}  // namespace
}  // namespace slung::sim
