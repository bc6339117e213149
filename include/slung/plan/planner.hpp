#pragma once
// Single-vehicle trajectory planner: augmented Lagrangian with an iLQR inner loop,
// seed Section 2.2, Algorithm 1, (2.14) and (2.23)-(2.26).
#include <memory>
#include <string>
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/plan/ilqr.hpp"
#include "slung/plan/safety.hpp"

namespace slung::plan {

struct PlanInfo {
  Status status = Status::Infeasible;
  std::string message;
  int outer_iterations = 0;
  int iterations = 0;           // total iLQR iterations
  double cost = 0.0;            // J_T of (2.14) (without the augmented terms)
  double max_violation = 0.0;   // max over all constraints of max(0, -c)
  double solve_ms = 0.0;
  // Complete plans (plan_to_goal) only: solves run, and where the trajectory ends.
  int attempts = 1;
  double final_distance = 0.0;  // [m] load to goal at the last node
  double final_speed = 0.0;     // [m/s] max of the load's and the vehicle's speed there
};

struct Plan {
  double dt = 0.05;             // [s] input period
  double t0 = 0.0;              // [s] time of x[0]
  std::vector<State> x;         // N+1 states of the planning model
  std::vector<Input> u;         // N inputs (zero-order hold)
  // Augmented-Lagrangian state at the end of the solve (one slot per constraint, planner layout),
  // so that a warm start from this plan pairs its inputs with its own multipliers and penalties.
  std::vector<double> multipliers, penalties;
  PlanInfo info;
  bool valid() const { return !x.empty(); }
};

/// The planner for a planning model M (model::SlungFirstOrder or model::SlungTimeDelay: Planner,
/// TimeDelayPlanner). The constraint stages it adds to the generic AL-iLQR layers (the safety
/// ellipsoids on the vehicle axis M::thrust_axis, the input limits and the minimum tension) are
/// the slung-specific part; docs/architecture.md.
template <class M>
class BasicPlanner {
 public:
  using Model = M;
  using Cost = solver::TrajectoryCost<M>;
  /// Allocates every buffer (horizon from scenario.planner). Throws InvalidInput on bad settings.
  /// Checks sc.planner (settings::validate). `horizon` > 0 overrides sc.planner.horizon (the
  /// complete-plan search grows it up to max_duration / dt, beyond the scenario key's range).
  explicit BasicPlanner(const Scenario& sc, int horizon = 0);
  ~BasicPlanner();
  BasicPlanner(const BasicPlanner&) = delete;
  BasicPlanner& operator=(const BasicPlanner&) = delete;

  /// Plans from x0 to rest at goal_load. With `warm` (a previous plan of this planner, any one),
  /// its inputs, multipliers and penalties shifted by (t0 - warm->t0) seed the solve; a plan
  /// without them (built by hand) seeds the inputs only.
  Plan plan(const State& x0, const Vec3& goal_load, double t0 = 0.0, const Plan* warm = nullptr);

  const M& model() const { return model_; }
  const SafetyModel& safety() const { return safety_; }
  SafetyModel& safety() { return safety_; }
  const PlannerSettings& settings() const { return settings_; }
  /// Overrides the wall-time budget [s] (<= 0: none; the simulator uses iteration budgets only so
  /// that runs are reproducible whatever the machine load).
  void set_time_budget(double seconds) { settings_.time_budget_s = seconds; }
  /// Max violation max(0, -c) of every planner constraint along a trajectory. Like plan(), it uses
  /// the planner's buffers: one planner per thread.
  double max_violation(const std::vector<State>& x, const std::vector<Input>& u) const;
  /// The augmented-Lagrangian trajectory cost that plan() hands to iLQR, with the goal, multipliers
  /// and penalties of the last plan() (tests check its derivatives against its values).
  const Cost& trajectory_cost() const;

 private:
  class AlCost;
  PlannerSettings settings_;
  M model_;
  ModelThrustAxis<M> axis_;
  SafetyModel safety_;
  std::unique_ptr<AlCost> cost_;
  solver::Ilqr<M> ilqr_;
};

using Planner = BasicPlanner<model::SlungFirstOrder>;
using TimeDelayPlanner = BasicPlanner<model::SlungTimeDelay>;
extern template class BasicPlanner<model::SlungFirstOrder>;
extern template class BasicPlanner<model::SlungTimeDelay>;

/// Where a trajectory comes to rest at the goal: the first node k from which every node is within
/// `position_tol` of the goal with load and vehicle slower than `speed_tol` (-1: none).
int rest_index(const std::vector<State>& x, const Vec3& goal_load, double position_tol, double speed_tol);

/// A complete plan: from x0 to rest at goal_load (load within planner.goal_tolerance and load and
/// vehicle below planner.goal_speed_tolerance at the last node), with the horizon chosen from the
/// task. The first solve's horizon is estimated from the distance (docs/planner.md, "Plan to the
/// goal"); while the plan is feasible but does not come to rest at the goal, the horizon grows by
/// half, warm-started from the last plan's inputs, up to planner.max_duration, and stops growing
/// when an extension no longer brings the end closer (a local minimum behind an obstacle). The
/// returned plan ends at the first node of rest (the hover tail is cut). Its status is the last
/// solve's, except that a feasible converged plan that does not reach the goal is GoalNotReached,
/// with the final distance and speed in the message. Iteration budgets only (no wall-time budget).
/// M: the planning model (default the first-order one; jobs pick it from vehicle.attitude_model).
template <class M = model::SlungFirstOrder>
Plan plan_to_goal(const Scenario& sc, const State& x0, const Vec3& goal_load);
extern template Plan plan_to_goal<model::SlungFirstOrder>(const Scenario&, const State&, const Vec3&);
extern template Plan plan_to_goal<model::SlungTimeDelay>(const Scenario&, const State&, const Vec3&);

}  // namespace slung::plan
