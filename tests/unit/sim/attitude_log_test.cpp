// Truth-model attitude logs (slung/sim/attitude_log.hpp), the identification fixtures of
// docs/identify.md: bad commands name their argument; a held roll setpoint is reached with unit
// gain; at a 90 deg heading a body roll is a world-frame pitch~ (seed (2.10)).
#include <gtest/gtest.h>

#include <cmath>

#include "slung/core/error.hpp"
#include "slung/sim/attitude_log.hpp"

namespace slung::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

AttitudeCommands held(double roll, double seconds, double yaw = 0.0) {
  AttitudeCommands c;
  const auto n = static_cast<std::size_t>(std::lround(seconds / c.dt));
  c.roll.assign(n, roll);
  c.pitch.assign(n, 0.0);
  c.yaw.assign(n, yaw);
  return c;
}

void expect_invalid(const AttitudeCommands& c, const char* field) {
  try {
    fly_attitude_commands(Scenario{}, c);
    FAIL() << "no InvalidInput for " << field;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(AttitudeLog, BadCommandsNameTheArgument) {
  AttitudeCommands c = held(0.1, 0.1);
  c.dt = 0.0105;  // not a multiple of the 1 ms truth step
  expect_invalid(c, "dt");
  c = held(0.1, 0.1);
  c.pitch.pop_back();
  expect_invalid(c, "pitch");
  c = held(0.1, 0.1);
  c.yaw.pop_back();
  expect_invalid(c, "yaw");
  c = held(0.1, 0.1);
  c.roll[3] = std::nan("");
  expect_invalid(c, "roll");
  c = held(70 * kDeg, 0.1);  // beyond 60 deg
  expect_invalid(c, "roll");
}

TEST(AttitudeLog, HeldRollIsReachedWithUnitGain) {
  const AttitudeCommands c = held(5 * kDeg, 2.0);
  const AttitudeLog log = fly_attitude_commands(Scenario{}, c);
  ASSERT_EQ(log.t.size(), 2000u);  // every truth step
  EXPECT_NEAR(log.t.front(), 0.001, 1e-12);
  EXPECT_NEAR(log.t.back(), 2.0, 1e-9);
  EXPECT_NEAR(log.roll_t.back(), 5 * kDeg, 0.02 * kDeg);
  EXPECT_NEAR(log.pitch_t.back(), 0.0, 0.02 * kDeg);
  // the 20 ms setpoint delay: nothing moves before it
  EXPECT_LT(std::abs(log.roll_t[15]), 1e-6);
  // about the truth's ~0.12 s mean residence time: 63 % reached between 0.1 and 0.2 s
  std::size_t k = 0;
  while (log.roll_t[k] < 0.632 * 5 * kDeg) ++k;
  EXPECT_GT(log.t[k], 0.10);
  EXPECT_LT(log.t[k], 0.20);
}

TEST(AttitudeLog, AtANinetyDegreeHeadingABodyRollIsAWorldPitch) {
  const AttitudeLog log = fly_attitude_commands(Scenario{}, held(5 * kDeg, 2.0, 90 * kDeg));
  // R = Rz(90) Rx(roll): R e3 = [sin roll, 0, cos roll], i.e. pitch~ = roll, roll~ = 0
  EXPECT_NEAR(log.pitch_t.back(), 5 * kDeg, 0.02 * kDeg);
  EXPECT_NEAR(log.roll_t.back(), 0.0, 0.02 * kDeg);
  const Quat& q = log.attitude.back();
  EXPECT_NEAR(q.norm(), 1.0, 1e-9);
}

}  // namespace
}  // namespace slung::sim
