#pragma once
// The wall-time budget of a whole command (the CLI's --time-limit, docs/cli.md). One process-wide
// deadline, set once by the caller before the work starts and read by the long loops (iLQR
// iterations, plan-to-goal solves, simulation steps, the team pipeline's stages and convex
// solves), which then stop with Status::TimeLimit and return what they have. Unset (the default
// for library users and tests): never passed. Reading it is one relaxed atomic load and, when
// set, one steady_clock read.
#include <chrono>

namespace slung {

using DeadlineClock = std::chrono::steady_clock;

/// Sets the command deadline `seconds` from now (<= 0 or non-finite: clears it).
void set_command_time_limit(double seconds);
/// Clears the command deadline.
void clear_command_deadline();
/// The deadline (time_point::max() when unset).
DeadlineClock::time_point command_deadline();
/// True once the deadline has passed.
bool command_deadline_passed();
/// Seconds left (+infinity when unset, 0 once passed).
double command_time_left();
/// The limit that was set [s] (0 when unset), for messages.
double command_time_limit();

/// Thrown by long single-threaded loops that have no result to return midway (the team's grid
/// maps and A*) once the deadline has passed; the pipeline that runs them catches it and answers
/// Status::TimeLimit. Never thrown when no deadline is set. Not for use inside parallel_for.
struct DeadlineReached {
  const char* where;
};
inline void throw_if_deadline_passed(const char* where) {
  if (command_deadline_passed()) throw DeadlineReached{where};
}

}  // namespace slung
