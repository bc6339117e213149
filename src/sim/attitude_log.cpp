// Attitude-response logs of the truth model (slung/sim/attitude_log.hpp).
#include "slung/sim/attitude_log.hpp"

#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/multirotor_body.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {

namespace {

constexpr double kMaxCommandTilt = 60.0 * 3.14159265358979323846 / 180.0;  // [rad]

void check_commands(const AttitudeCommands& cmd, double truth_dt) {
  if (!(cmd.dt > 0.0) || !std::isfinite(cmd.dt))
    throw InvalidInput("dt", fmt::format("must be > 0, got {}", cmd.dt));
  const double per = cmd.dt / truth_dt;
  if (std::abs(per - std::round(per)) > 1e-6 || std::round(per) < 1.0)
    throw InvalidInput("dt", fmt::format("must be a multiple of the truth step {} s, got {} s", truth_dt, cmd.dt));
  if (cmd.pitch.size() != cmd.roll.size())
    throw InvalidInput("pitch", fmt::format("has {} commands, roll has {}", cmd.pitch.size(), cmd.roll.size()));
  if (!cmd.yaw.empty() && cmd.yaw.size() != cmd.roll.size())
    throw InvalidInput("yaw", fmt::format("has {} commands, roll has {} (or give none)", cmd.yaw.size(), cmd.roll.size()));
  auto check = [](const std::vector<double>& v, const char* key, double limit) {
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]) || std::abs(v[k]) > limit)
        throw InvalidInput(key, fmt::format("command {}: must be finite and within +-{:.4g} rad, got {}", k, limit, v[k]));
  };
  check(cmd.roll, "roll", kMaxCommandTilt);
  check(cmd.pitch, "pitch", kMaxCommandTilt);
  check(cmd.yaw, "yaw", 1e3);
}

}  // namespace

AttitudeLog fly_attitude_commands(const Scenario& sc, const AttitudeCommands& cmd) {
  SlungTruthModel truth = SlungTruthModel::from(sc);
  check_commands(cmd, truth.dt());
  const int per = static_cast<int>(std::lround(cmd.dt / truth.dt()));
  const double yaw0 = cmd.yaw.empty() ? 0.0 : cmd.yaw.front();
  const TruthParams& p = truth.params();
  truth.reset(TruthState::at_rest(sc.start_load, p.cable_length, yaw0), truth.hover_setpoint(yaw0));
  const double mg = (p.mass_vehicle + p.mass_load) * p.gravity;
  AttitudeLog log;
  const std::size_t n = cmd.roll.size() * static_cast<std::size_t>(per);
  log.t.reserve(n);
  log.attitude.reserve(n);
  log.roll_t.reserve(n);
  log.pitch_t.reserve(n);
  for (std::size_t k = 0; k < cmd.roll.size(); ++k) {
    AttitudeSetpoint sp;
    sp.roll = cmd.roll[k];
    sp.pitch = cmd.pitch[k];
    sp.yaw = cmd.yaw.empty() ? 0.0 : cmd.yaw[k];
    sp.thrust = mg / (std::cos(sp.roll) * std::cos(sp.pitch));
    truth.command(truth.time(), sp);
    for (int i = 0; i < per; ++i) {
      truth.step();
      double rt = 0.0, pt = 0.0;
      tilt_from_attitude(truth.state().attitude, rt, pt);
      log.t.push_back(truth.time());
      log.attitude.push_back(truth.state().attitude);
      log.roll_t.push_back(rt);
      log.pitch_t.push_back(pt);
    }
  }
  return log;
}

}  // namespace slung::sim
