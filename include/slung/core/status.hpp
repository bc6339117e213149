#pragma once
#include <string_view>

namespace slung {

/// Outcome of a planner / controller / flight. Serialized as the snake_case names below.
enum class Status {
  Solved,          // converged and every constraint satisfied (checked, not assumed)
  MaxIterations,   // iteration budget exhausted
  TimeLimit,       // wall-time budget exhausted
  Infeasible,      // constraints could not be satisfied / a stage found no feasible point
  Stalled,         // no descent step at maximum regularization, and not a stationary point
  GoalNotReached,  // complete plan: feasible, but it does not end at the goal at rest
  NumericalError,  // NaN/Inf or a failed factorization
  InvalidInput,    // rejected input (only used where an exception is not appropriate)
  Reached,         // closed loop: goal reached without collision, cable taut
  Collision,       // closed loop: true geometry intersected an obstacle or the floor
  Slack,           // closed loop: a cable went slack
  NotReached,      // closed loop: time ran out before the goal
  Diverged,        // closed loop: state blew up
};

constexpr std::string_view to_string(Status s) {
  switch (s) {
    case Status::Solved: return "solved";
    case Status::MaxIterations: return "max_iterations";
    case Status::TimeLimit: return "time_limit";
    case Status::Infeasible: return "infeasible";
    case Status::Stalled: return "stalled";
    case Status::GoalNotReached: return "goal_not_reached";
    case Status::NumericalError: return "numerical_error";
    case Status::InvalidInput: return "invalid_input";
    case Status::Reached: return "reached";
    case Status::Collision: return "collision";
    case Status::Slack: return "slack";
    case Status::NotReached: return "not_reached";
    case Status::Diverged: return "diverged";
  }
  return "unknown";
}

}  // namespace slung
