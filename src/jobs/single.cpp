// Single-vehicle CLI jobs: `slung plan` (one complete solve, densely checked), `slung simulate`
// (the closed loop sim::fly_single) and `slung bench` (seed Section 4.1).
#include "slung/jobs/single.hpp"

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "slung/control/mpc.hpp"
#include "slung/control/reference.hpp"
#include "slung/core/deadline.hpp"
#include "slung/core/stats.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/plan/near_obstacles.hpp"
#include "slung/plan/planner.hpp"
#include "slung/sim/closed_loop.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/sim/single.hpp"

namespace slung::jobs {

using model::Idx;
using model::Input;
using model::State;
using Clock = std::chrono::steady_clock;
using sim::check_single;
using sim::SingleCheck;
using sim::to_trajectory;

namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

const char* method_name(MinkowskiMethod m) { return m == MinkowskiMethod::TraceMin ? "trace_min" : "directional"; }

}  // namespace

namespace {

template <class M>
Result plan_single_with(const Scenario& sc) {
  // A complete plan (plan::plan_to_goal): horizon from the task, iteration budgets only, so that
  // the result does not depend on the machine's load.
  const M mdl = M::from(sc);
  const State x0 = mdl.rest_state(sc.start_load);
  const plan::Plan p = plan::plan_to_goal_near<M>(sc, x0, sc.goal_load);
  const control::Reference ref = control::make_reference(mdl, p, 0.01);
  Result r;
  r.system = "single";
  r.command = "plan";
  r.trajectory = to_trajectory(mdl, 0.0, ref.dt, ref.x, ref.u);
  const SingleCheck chk = check_single(sc, r.trajectory);
  r.status = p.info.status;
  r.message = p.info.message;
  if ((r.status == Status::Solved || r.status == Status::GoalNotReached) && !chk.ok) {
    r.status = Status::Infeasible;
    r.message = "dense check failed: " + chk.failure;
  }
  // The goal test again on the trajectory as written (what a user flies).
  const Vec3 end_p = r.trajectory.load_position.back();
  const double end_dist = (end_p - sc.goal_load).norm();
  const double end_speed =
      std::max(r.trajectory.load_velocity.back().norm(), r.trajectory.vehicles[0].velocity.back().norm());
  if (r.status == Status::Solved &&
      (end_dist > sc.planner.goal_tolerance || end_speed > sc.planner.goal_speed_tolerance)) {
    r.status = Status::GoalNotReached;
    r.message = fmt::format("the trajectory ends {:.3f} m from the goal at {:.3f} m/s (tolerances {} m, {} m/s)",
                            end_dist, end_speed, sc.planner.goal_tolerance, sc.planner.goal_speed_tolerance);
  }
  SinglePlanMetrics& m = r.metrics.emplace<SinglePlanMetrics>();
  static_cast<SingleCheckMetrics&>(m) = chk.metrics;
  m.planner.outer_iterations = p.info.outer_iterations;
  m.planner.iterations = p.info.iterations;
  m.planner.cost = p.info.cost;
  m.planner.max_violation = p.info.max_violation;
  m.planner.solves = p.info.attempts;
  m.planner.horizon_s = p.dt * static_cast<double>(p.u.size());
  m.planner.minkowski = method_name(sc.planner.minkowski);
  m.final_goal_distance = end_dist;
  m.final_speed = end_speed;
  r.timing = SinglePlanTiming{p.info.solve_ms};
  r.extras.safety_ellipsoids = sim::safety_ellipsoids(sc);
  r.extras.tension_bounds = TensionBounds{0.0, std::nullopt};  // no upper bound
  return r;
}

}  // namespace

Result plan_single(const Scenario& sc) {
  return sc.vehicle.attitude_model == AttitudeModel::TimeDelay ? plan_single_with<model::SlungTimeDelay>(sc)
                                                               : plan_single_with<model::SlungFirstOrder>(sc);
}

Result simulate_single(const Scenario& sc, std::uint64_t seed) { return sim::fly_single(sc, seed); }

namespace {

template <class M>
nlohmann::json bench_single_with(const Scenario& sc, int repeats) {
  plan::BasicPlanner<M> planner(sc);
  const auto& mdl = planner.model();
  const State x0 = mdl.rest_state(sc.start_load);
  std::vector<double> cold, warm, mpc_ms;
  plan::Plan p;
  for (int i = 0; i < repeats; ++i) {
    p = planner.plan(x0, sc.goal_load);
    cold.push_back(p.info.solve_ms);
    if (command_deadline_passed()) break;  // --time-limit: report what was timed
  }
  // Complete plans (what `slung plan` runs), a few repeats.
  std::vector<double> complete;
  std::string complete_status;
  for (int i = 0; i < std::min(repeats, 5); ++i) {
    const plan::Plan c = plan::plan_to_goal<M>(sc, x0, sc.goal_load);
    complete.push_back(c.info.solve_ms);
    complete_status = std::string(to_string(c.info.status));
    if (command_deadline_passed()) break;
  }
  // Warm: replan every 0.1 s along the plan's own prediction, warm-started from the previous plan.
  control::Reference ref = control::make_reference(mdl, p, 0.01);
  plan::Plan prev = p;
  for (int i = 1; i <= std::max(repeats, 30); ++i) {
    const double t = 0.1 * i;
    State xs;
    Input us;
    ref.sample(t, xs, us);
    plan::Plan q = planner.plan(xs, sc.goal_load, t, &prev);
    warm.push_back(q.info.solve_ms);
    prev = std::move(q);
    if (t > ref.t_end() - 0.5 || command_deadline_passed()) break;
  }
  // MPC: step along the cold plan's reference from slightly perturbed states.
  control::BasicMpc<M> mpc(sc);
  mpc.set_goal(sc.goal_load);
  mpc.set_reference(&ref);
  sim::Rng rng(1, 7);
  const int steps = static_cast<int>((ref.t_end() - 0.1) / 0.01);
  for (int i = 0; i < steps; ++i) {
    const double t = 0.01 * i;
    State xs;
    Input us;
    ref.sample(t, xs, us);
    xs.segment<3>(Idx::xL) += rng.normal3(0.01);
    const auto t0 = Clock::now();
    mpc.step(t, xs);
    if (i > 0) mpc_ms.push_back(ms_between(t0, Clock::now()));
    if (command_deadline_passed()) break;
  }
  return {{"scenario", sc.name},
          {"planner_cold_ms", summary_stats(cold)},
          {"planner_warm_ms", summary_stats(warm)},
          {"mpc_step_ms", summary_stats(mpc_ms)},
          {"planner_status", std::string(to_string(p.info.status))},
          {"complete_plan_ms", summary_stats(complete)},
          {"complete_plan_status", complete_status},
          {"time_limit_reached", command_deadline_passed()}};
}

}  // namespace

nlohmann::json bench_single(const Scenario& sc, int repeats) {
  return sc.vehicle.attitude_model == AttitudeModel::TimeDelay ? bench_single_with<model::SlungTimeDelay>(sc, repeats)
                                                               : bench_single_with<model::SlungFirstOrder>(sc, repeats);
}

}  // namespace slung::jobs
