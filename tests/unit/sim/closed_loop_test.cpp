// The closed-loop harness (sim/closed_loop.hpp) on its own, with a toy plant: tick order and
// counts, the goal hold (reset when the load leaves), a check that stops the flight, and the
// command deadline.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "slung/core/deadline.hpp"
#include "slung/sim/closed_loop.hpp"

namespace slung::sim {
namespace {

// A point load on a line at x(t): the control sets its velocity toward `target`.
struct Toy {
  double h = 0.001, t = 0.0, x = 0.0, v = 0.0, target = 1.0, speed = 1.0;
  std::string log;  // r = replan, c = control, a = advance (latch is every step, not logged)
  int replans = 0, controls = 0, latches = 0, advances = 0;
};

auto hooks_for(Toy& p, FlightRecord& rec, std::optional<LoopEnd> (*check)(const Toy&) = nullptr) {
  return LoopHooks{
      .time = [&p] { return p.t; },
      .replan = [&p](double) { ++p.replans; p.log += 'r'; },
      .latch = [&p](double) { ++p.latches; },
      .control =
          [&p, &rec](double t) {
            ++p.controls;
            p.log += 'c';
            const double e = p.target - p.x;
            p.v = std::abs(e) < 1e-3 ? 0.0 : (e > 0 ? p.speed : -p.speed);
            push_load(rec.flown, t, Vec3(p.x, 0, 0), Vec3(p.v, 0, 0));
            push_load(rec.reference, t, Vec3(p.target, 0, 0), Vec3::Zero());
          },
      .check = [&p, check](double) -> std::optional<LoopEnd> { return check ? check(p) : std::nullopt; },
      .advance =
          [&p](double) {
            ++p.advances;
            if (p.log.size() < 64) p.log += 'a';
            p.x += p.v * p.h;
            p.t += p.h;
          },
  };
}

// Reached when within `tolerance` and slower than `speed` for 0.5 s.
GoalHold goal_at(const Vec3& p, double tolerance, double speed) {
  GoalHold g;
  g.goal = p;
  g.tolerance = tolerance;
  g.speed_tolerance = speed;
  g.hold = 0.5;
  return g;
}

TEST(ClosedLoop, TicksInOrderAndRunsOutAsNotReached) {
  Toy p;
  p.speed = 0.0;  // never moves: runs out of steps
  FlightRecord rec(0);
  GoalHold goal = goal_at(Vec3(1, 0, 0), 0.05, 0.1);
  const TickSchedule s{.max_steps = 1000, .per_control = 10, .per_replan = 100};
  const LoopEnd end = run_closed_loop(s, goal, rec, hooks_for(p, rec));
  EXPECT_EQ(end.status, Status::NotReached);
  EXPECT_EQ(p.controls, 101);  // k = 0, 10, ..., 1000
  EXPECT_EQ(p.replans, 11);
  EXPECT_EQ(p.latches, 1001);
  EXPECT_EQ(p.advances, 1001);
  EXPECT_EQ(rec.flown.size(), 101u);
  EXPECT_EQ(rec.reference.size(), 101u);
  EXPECT_EQ(p.log.substr(0, 6), "rcaaaa");  // replan, control, then the truth steps
}

TEST(ClosedLoop, ReachedOnlyAfterTheHold) {
  Toy p;
  FlightRecord rec(0);
  GoalHold goal = goal_at(Vec3(1, 0, 0), 0.01, 0.1);
  const TickSchedule s{.max_steps = 5000, .per_control = 10, .per_replan = 0};
  const LoopEnd end = run_closed_loop(s, goal, rec, hooks_for(p, rec));
  ASSERT_EQ(end.status, Status::Reached) << end.message;
  EXPECT_EQ(p.replans, 0);
  // The load arrives at t ~ 1 s and must stay 0.5 s: the flight ends near t = 1.5 s.
  EXPECT_NEAR(rec.flown.t.back(), 1.5, 0.02);
  EXPECT_NE(end.message.find("held for 0.5 s"), std::string::npos) << end.message;
}

TEST(ClosedLoop, LeavingTheGoalResetsTheHold) {
  GoalHold goal = goal_at(Vec3::Zero(), 0.1, 1.0);
  EXPECT_FALSE(goal.update(0.0, Vec3::Zero(), Vec3::Zero()));
  EXPECT_FALSE(goal.update(0.4, Vec3::Zero(), Vec3::Zero()));
  EXPECT_FALSE(goal.update(0.45, Vec3(1, 0, 0), Vec3::Zero()));  // left: the hold restarts
  EXPECT_FALSE(goal.update(0.6, Vec3::Zero(), Vec3::Zero()));
  EXPECT_FALSE(goal.update(1.0, Vec3::Zero(), Vec3::Zero()));
  EXPECT_TRUE(goal.update(1.1, Vec3::Zero(), Vec3::Zero()));
  // Too fast at the goal does not count.
  GoalHold fast = goal;
  fast.since = -1.0;
  EXPECT_FALSE(fast.update(0.0, Vec3::Zero(), Vec3(2, 0, 0)));
  EXPECT_FALSE(fast.update(1.0, Vec3::Zero(), Vec3(2, 0, 0)));
}

TEST(ClosedLoop, ACheckStopsTheFlightWithItsStatus) {
  Toy p;
  FlightRecord rec(0);
  GoalHold goal = goal_at(Vec3(5, 0, 0), 0.01, 0.1);
  const TickSchedule s{.max_steps = 5000, .per_control = 10, .per_replan = 0};
  const LoopEnd end = run_closed_loop(s, goal, rec, hooks_for(p, rec, [](const Toy& q) -> std::optional<LoopEnd> {
    if (q.x > 0.3) return LoopEnd{Status::Collision, "hit the wall"};
    return std::nullopt;
  }));
  EXPECT_EQ(end.status, Status::Collision);
  EXPECT_EQ(end.message, "hit the wall");
  EXPECT_NEAR(rec.flown.load_position.back().x(), 0.3, 0.011);
}

TEST(ClosedLoop, TheCommandDeadlineEndsTheFlightAsTimeLimit) {
  Toy p;
  FlightRecord rec(0);
  GoalHold goal = goal_at(Vec3(1, 0, 0), 0.01, 0.1);
  set_command_time_limit(1e-3);
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const LoopEnd end = run_closed_loop(TickSchedule{.max_steps = 100, .per_control = 10}, goal, rec, hooks_for(p, rec));
  clear_command_deadline();
  EXPECT_EQ(end.status, Status::TimeLimit);
  EXPECT_EQ(p.controls, 0);
  EXPECT_NE(end.message.find("--time-limit"), std::string::npos);
}

}  // namespace
}  // namespace slung::sim
