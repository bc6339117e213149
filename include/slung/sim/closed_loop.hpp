#pragma once
// The closed-loop harness shared by the single-vehicle simulator (sim::fly_single) and the team
// simulator (team::fly_team): the multi-rate tick schedule on the truth model's step with the
// command deadline (--time-limit), the recording of the flown trajectory and of the reference
// being tracked at the control (result) step, the "reached and held" goal logic, and the
// messages of the outcomes they share. What each simulator does at a tick (planning, control,
// disturbances, its collision and slack policy, its metrics) stays in its callbacks.
//
// The loop, for k = 0 .. max_steps at t = hooks.time() (the truth model's time before step k):
//   1. the command deadline has passed: TimeLimit, stop (what was flown is kept);
//   2. a replan tick (k % per_replan == 0, per_replan > 0): hooks.replan(t);
//   3. every step: hooks.latch(t) (e.g. a pending plan taking effect after the planner latency);
//   4. a control tick (k % per_control == 0): hooks.control(t) commands the vehicles and records
//      one sample of the flown trajectory and of the reference (FlightRecord); hooks.check(t) may
//      stop the flight (diverged, collision, slack: its status and message); then the goal hold
//      on the load state just recorded: Reached, stop;
//   5. hooks.advance(t): disturbances and one truth-model step.
// When the steps run out the outcome is NotReached (the caller writes its message, see
// not_reached_message). Nothing is allocated per step beyond the recorded samples themselves.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/core/types.hpp"

namespace slung::sim {

/// Tick rates as multiples of the truth step: steps k = 0 .. max_steps (inclusive), a control
/// tick every per_control steps, a replan tick every per_replan steps (0: no replanning).
struct TickSchedule {
  long long max_steps = 0;
  int per_control = 1;
  int per_replan = 0;
  bool control_due(long long k) const { return k % per_control == 0; }
  bool replan_due(long long k) const { return per_replan > 0 && k % per_replan == 0; }
};

/// How a flight ended (the status and message of its Result, before a simulator's own
/// post-processing, e.g. the team's slack and flown-through collisions).
struct LoopEnd {
  Status status = Status::NotReached;
  std::string message;
};

/// "Reached and held": the load within `tolerance` of `goal` and slower than `speed_tolerance` at
/// every control tick for `hold` seconds. The hold starts at the first such tick with
/// t + 1e-9 >= not_before (the team: the plan's end; the single vehicle: any time) and is reset by
/// a tick outside the tolerances; reached when t - since >= hold - hold_slack.
struct GoalHold {
  Vec3 goal = Vec3::Zero();
  double tolerance = 0.0;        // [m]
  double speed_tolerance = 0.0;  // [m/s]
  double not_before = -std::numeric_limits<double>::infinity();  // [s]
  double hold = 0.5;             // [s]
  double hold_slack = 0.0;       // [s]
  double since = -1.0;           // [s] start of the current hold, < 0: none

  /// One control tick with the load at (p, v); true once reached and held.
  bool update(double t, const Vec3& p, const Vec3& v) {
    const bool at_goal = (p - goal).norm() < tolerance && v.norm() < speed_tolerance;
    if (at_goal && t + 1e-9 >= not_before && since < 0) since = t;
    if (!at_goal) since = -1.0;
    return since >= 0 && t - since >= hold - hold_slack;
  }
  std::string reached_message() const {
    return fmt::format("goal reached at t = {:.2f} s and held for {:.1f} s", since, hold);
  }
};

/// The message of a flight stopped by the command deadline at t.
inline std::string time_limit_message(double t) {
  return fmt::format("stopped at t = {:.2f} s: the command's time limit ({} s, --time-limit) was reached", t,
                     command_time_limit());
}
/// The message of a flight that ran out of steps `within` seconds, `distance` from the goal.
inline std::string not_reached_message(double within, double distance) {
  return fmt::format("goal not reached within {:.1f} s (load {:.2f} m from the goal)", within, distance);
}

// ---- recording -------------------------------------------------------------------------------

/// A Trajectory with `vehicles` vehicle and cable tracks and no samples.
inline Trajectory empty_trajectory(std::size_t vehicles) {
  Trajectory tr;
  tr.vehicles.resize(vehicles);
  tr.cables.resize(vehicles);
  return tr;
}
/// Appends time t and the load state of a new sample; push_vehicle then adds each vehicle's.
inline void push_load(Trajectory& tr, double t, const Vec3& position, const Vec3& velocity) {
  tr.t.push_back(t);
  tr.load_position.push_back(position);
  tr.load_velocity.push_back(velocity);
}
inline void push_vehicle(Trajectory& tr, std::size_t i, const Vec3& position, const Vec3& velocity,
                         const Quat& attitude, double thrust, const Vec3& tension) {
  auto& v = tr.vehicles[i];
  v.position.push_back(position);
  v.velocity.push_back(velocity);
  v.attitude.push_back(attitude);
  v.thrust.push_back(thrust);
  tr.cables[i].tension.push_back(tension);
}
/// Appends sample s of `src` to `dst` at time t.
inline void push_sample(Trajectory& dst, const Trajectory& src, std::size_t s, double t) {
  push_load(dst, t, src.load_position[s], src.load_velocity[s]);
  for (std::size_t i = 0; i < src.vehicles.size(); ++i) {
    const auto& v = src.vehicles[i];
    push_vehicle(dst, i, v.position[s], v.velocity[s], v.attitude[s], v.thrust[s], src.cables[i].tension[s]);
  }
}
/// Index of the sample of a reference sampled every dt nearest to time t (held after its end).
inline std::size_t nearest_sample(const Trajectory& tr, double dt, double t) {
  return std::min(tr.size() - 1, static_cast<std::size_t>(std::lround(std::max(0.0, t - tr.t.front()) / dt)));
}

/// What a flight records at each control tick: the flown trajectory and the reference being
/// tracked, one sample each (Result::trajectory and Result::reference).
struct FlightRecord {
  Trajectory flown, reference;
  explicit FlightRecord(std::size_t vehicles) : flown(empty_trajectory(vehicles)), reference(empty_trajectory(vehicles)) {}
  /// Sample count for means over the flight (at least 1).
  double samples() const { return std::max<double>(1.0, static_cast<double>(flown.size())); }
};

/// Sums of squared tracking errors over the recorded samples, for RMSEs.
struct SquaredError {
  Vec3 axis2 = Vec3::Zero();  // per axis
  double norm2 = 0.0;         // of the error norms
  void add(const Vec3& e) {
    norm2 += e.squaredNorm();
    axis2 += e.cwiseAbs2();
  }
  Vec3 rms_axis(double n) const { return (axis2 / n).cwiseSqrt(); }
  double rms(double n) const { return std::sqrt(norm2 / n); }
  /// sqrt(sum of the per-axis sums / n): the same quantity as rms(), summed per axis first.
  double rms_of_axes(double n) const { return std::sqrt(axis2.sum() / n); }
};

/// The safety ellipsoids written with a result (sizes of the bodies the checks use).
inline SafetyEllipsoids safety_ellipsoids(const Scenario& sc) {
  SafetyEllipsoids s;
  s.vehicle_radius = sc.vehicle.radius;
  s.vehicle_half_height = 0.5 * sc.vehicle.height;
  s.cable_radius = sc.cable.radius;
  s.load_radius = sc.load.radius;
  return s;
}

// ---- the loop --------------------------------------------------------------------------------

/// The callbacks of one flight (see the top of this file). Build with designated initializers:
///   sim::LoopHooks{.time = ..., .replan = ..., .latch = ..., .control = ..., .check = ..., .advance = ...}
/// time() -> double; replan, latch, control, advance (double t); check(double t) ->
/// std::optional<LoopEnd>. A hook with nothing to do is NoHook{}.
template <class Time, class Replan, class Latch, class Control, class Check, class Advance>
struct LoopHooks {
  Time time;
  Replan replan;
  Latch latch;
  Control control;
  Check check;
  Advance advance;
};
struct NoHook {
  void operator()(double) const {}
};

/// Runs the closed loop (top of this file). `record` is the FlightRecord that hooks.control
/// appends to; the goal hold reads its last flown load sample.
template <class Hooks>
LoopEnd run_closed_loop(const TickSchedule& s, GoalHold& goal, const FlightRecord& record, Hooks&& hooks) {
  for (long long k = 0; k <= s.max_steps; ++k) {
    const double t = hooks.time();
    if (command_deadline_passed()) return {Status::TimeLimit, time_limit_message(t)};
    if (s.replan_due(k)) hooks.replan(t);
    hooks.latch(t);
    if (s.control_due(k)) {
      hooks.control(t);
      if (std::optional<LoopEnd> stop = hooks.check(t)) return std::move(*stop);
      const Trajectory& f = record.flown;
      if (goal.update(t, f.load_position.back(), f.load_velocity.back())) return {Status::Reached, goal.reached_message()};
    }
    hooks.advance(t);
  }
  return {};
}

}  // namespace slung::sim
