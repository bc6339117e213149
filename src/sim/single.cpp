// Single-vehicle jobs: plan, closed-loop simulation, benchmark (seed Section 4.1).
#include "slung/sim/single.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/control/mpc.hpp"
#include "slung/core/stats.hpp"
#include "slung/control/reference.hpp"
#include "slung/geometry/clearance.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {

using model::Idx;
using model::Input;
using model::State;
using Clock = std::chrono::steady_clock;

namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

Quat attitude_of(const State& x) {
  return Quat(Eigen::AngleAxisd(x(Idx::pitch), Vec3::UnitY()) * Eigen::AngleAxisd(x(Idx::roll), Vec3::UnitX()));
}

void push_model_sample(Trajectory& tr, const model::SlungFirstOrder& m, double t, const State& x, const Input& u) {
  tr.t.push_back(t);
  tr.load_position.push_back(x.segment<3>(Idx::xL));
  tr.load_velocity.push_back(x.segment<3>(Idx::vL));
  auto& v = tr.vehicles[0];
  v.position.push_back(model::SlungFirstOrder::vehicle_position(x));
  v.velocity.push_back(model::SlungFirstOrder::vehicle_velocity(x));
  v.attitude.push_back(attitude_of(x));
  v.thrust.push_back(u(0));
  const Vec3 q = x.segment<3>(Idx::q);
  tr.cables[0].tension.push_back(m.tension(x, u) * q / q.norm());
}

Trajectory empty_single_trajectory() {
  Trajectory tr;
  tr.vehicles.resize(1);
  tr.cables.resize(1);
  return tr;
}

SafetyEllipsoids safety_extras(const Scenario& sc) {
  SafetyEllipsoids s;
  s.vehicle_radius = sc.vehicle.radius;
  s.vehicle_half_height = 0.5 * sc.vehicle.height;
  s.cable_radius = sc.cable.radius;
  s.load_radius = sc.load.radius;
  return s;
}

std::optional<double> opt_num(bool present, double v) { return present ? std::optional<double>(v) : std::nullopt; }

/// min_clearance of the single-vehicle metrics: null without obstacles; per obstacle the worst of
/// vehicle, cable and load (`worst` holds three values per obstacle).
SingleClearances single_clearances(const Scenario& sc, const geometry::Clearance& minc, const std::vector<double>& worst) {
  const bool has_obs = !sc.obstacles.empty();
  SingleClearances c;
  c.vehicle = opt_num(has_obs, minc.vehicle);
  c.cable = opt_num(has_obs, minc.cable);
  c.load = opt_num(has_obs, minc.load);
  for (std::size_t j = 0; j < sc.obstacles.size(); ++j)
    c.per_obstacle.push_back({j, sc.obstacles[j].name, worst[3 * j], worst[3 * j + 1], worst[3 * j + 2]});
  return c;
}

const char* method_name(MinkowskiMethod m) { return m == MinkowskiMethod::TraceMin ? "trace_min" : "directional"; }

}  // namespace

Trajectory to_trajectory(const model::SlungFirstOrder& m, double t0, double dt, const std::vector<State>& x,
                         const std::vector<Input>& u) {
  Trajectory tr = empty_single_trajectory();
  for (std::size_t i = 0; i < x.size(); ++i)
    push_model_sample(tr, m, t0 + dt * static_cast<double>(i), x[i], u[std::min(i, u.size() - 1)]);
  return tr;
}

SingleCheck check_single(const Scenario& sc, const Trajectory& tr) {
  SingleCheck out;
  geometry::ClearanceChecker cc(sc);
  const std::size_t n_obs = sc.obstacles.size();
  std::vector<double> per(3 * n_obs), worst(3 * n_obs, 1e9);
  geometry::Clearance minc;
  double floor_min = 1e9, tension_min = 1e9, tilt_max = 0.0, f_min = 1e9, f_max = -1e9, cable_angle_max = 0.0;
  const auto& veh = tr.vehicles.at(0);
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const auto c = cc.obstacles(tr.load_position[i], veh.position[i], veh.attitude[i], per.data());
    minc.vehicle = std::min(minc.vehicle, c.vehicle);
    minc.cable = std::min(minc.cable, c.cable);
    minc.load = std::min(minc.load, c.load);
    for (std::size_t j = 0; j < per.size(); ++j) worst[j] = std::min(worst[j], per[j]);
    floor_min = std::min(floor_min, cc.floor_clearance(tr.load_position[i], veh.position[i], veh.attitude[i]));
    const Vec3 cable = veh.position[i] - tr.load_position[i];
    tension_min = std::min(tension_min, tr.cables[0].tension[i].dot(cable.normalized()));
    cable_angle_max = std::max(cable_angle_max, std::acos(std::clamp(cable.normalized().z(), -1.0, 1.0)));
    const Vec3 n = veh.attitude[i] * Vec3::UnitZ();
    tilt_max = std::max(tilt_max, std::acos(std::clamp(n.z(), -1.0, 1.0)));
    f_min = std::min(f_min, veh.thrust[i]);
    f_max = std::max(f_max, veh.thrust[i]);
  }
  auto& m = out.metrics;
  m.min_clearance = single_clearances(sc, minc, worst);
  m.min_floor_clearance = floor_min;
  m.min_cable_tension = tension_min;
  m.max_tilt_deg = tilt_max * 180.0 / M_PI;
  m.max_cable_angle_deg = cable_angle_max * 180.0 / M_PI;  // from the vertical
  m.thrust_range = {f_min, f_max};
  auto fail = [&](std::string why) {
    if (out.ok) out.failure = std::move(why);
    out.ok = false;
  };
  if (n_obs && minc.vehicle < 0) fail(fmt::format("vehicle body intersects an obstacle ({:.3f} m)", minc.vehicle));
  if (n_obs && minc.cable < 0) fail(fmt::format("cable intersects an obstacle ({:.3f} m)", minc.cable));
  if (n_obs && minc.load < 0) fail(fmt::format("load intersects an obstacle ({:.3f} m)", minc.load));
  if (floor_min < 0) fail(fmt::format("the system goes {:.3f} m below the floor", -floor_min));
  if (tension_min <= 0) fail(fmt::format("cable goes slack (tension {:.3f} N)", tension_min));
  if (tilt_max > sc.vehicle.max_tilt + 1e-3)
    fail(fmt::format("tilt {:.1f} deg exceeds max_tilt_deg", tilt_max * 180.0 / M_PI));
  if (f_min < sc.vehicle.thrust_min - 1e-6 || f_max > sc.vehicle.thrust_max + 1e-6)
    fail(fmt::format("thrust [{:.2f}, {:.2f}] N outside thrust_range", f_min, f_max));
  m.dense_check = out.ok ? "passed" : out.failure;
  return out;
}

Result plan_single(const Scenario& sc) {
  // A complete plan (plan::plan_to_goal): horizon from the task, iteration budgets only, so that
  // the result does not depend on the machine's load.
  const model::SlungFirstOrder mdl(model::FirstOrderParams::from(sc));
  const State x0 = mdl.rest_state(sc.start_load);
  const plan::Plan p = plan::plan_to_goal(sc, x0, sc.goal_load);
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
  r.extras.safety_ellipsoids = safety_extras(sc);
  r.extras.tension_bounds = TensionBounds{0.0, std::nullopt};  // no upper bound
  return r;
}

Result simulate_single(const Scenario& sc_in, std::uint64_t seed) {
  Scenario sc = sc_in;
  sc.simulation.seed = seed;
  const SimulationSettings& ss = sc.simulation;
  ElasticSlungTruthModel truth = ElasticSlungTruthModel::from(sc);
  plan::Planner planner(sc);
  planner.set_time_budget(0.0);
  control::Mpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  WindModel wind(ss, seed);
  SensorModel sensor(ss, seed);
  geometry::ClearanceChecker cc(sc);
  const auto& mdl = planner.model();

  truth.reset(TruthState::at_rest(sc.start_load, truth.params().cable_length), truth.hover_setpoint());
  const double h = truth.dt();
  const int per_control = std::max(1, static_cast<int>(std::lround(1.0 / (ss.control_rate * h))));
  const int per_replan = std::max(1, static_cast<int>(std::lround(1.0 / (ss.replan_rate * h))));
  const long long max_steps = static_cast<long long>(std::ceil(ss.duration / h));

  // Active and pending plans (a plan takes effect after the planner's latency).
  plan::Plan active_plan, pending_plan;
  control::Reference active_ref, pending_ref;
  double pending_at = -1.0;
  const State rest_start = mdl.rest_state(sc.start_load);
  active_ref.t0 = 0.0;
  active_ref.x.assign(2, rest_start);
  active_ref.u.assign(2, mdl.hover_input());
  mpc.set_reference(&active_ref);

  Result r;
  r.system = "single";
  r.command = "simulate";
  r.trajectory = empty_single_trajectory();
  Trajectory ref_tr = empty_single_trajectory();
  std::vector<double> plan_ms, mpc_ms, plan_t, mpc_t, clr_t, clr_v, clr_c, clr_l;
  std::map<std::string, int> plan_status;
  std::map<std::string, int> mpc_status{{"converged", 0}, {"iteration_limit", 0}, {"stalled", 0}, {"fallback", 0}};
  int mpc_tension_floor = 0;
  double min_tension = 1e9, min_floor = 1e9, err_l2 = 0.0, err_v2 = 0.0, max_cable_angle = 0.0;
  Vec3 err_l_axis2 = Vec3::Zero(), err_v_axis2 = Vec3::Zero();
  geometry::Clearance minc;
  std::vector<double> per(3 * sc.obstacles.size()), worst(3 * sc.obstacles.size(), 1e9);
  Status status = Status::NotReached;
  std::string message;
  double reached_since = -1.0;
  Input u = mdl.hover_input();
  ExternalForces ext;
  long long k = 0;
  double step_min_tension = 1e9;
  // The planning model's cable has the nominal length: the measured cable direction at that length
  // (the elastic truth cable is stretched by ~1 mm, and shorter while slack).
  const double l_nom = sc.cable.length;
  auto measured = [&]() {
    State xm = sensor.measure(truth.state());
    const double lq = xm.segment<3>(Idx::q).norm();
    if (lq > 1e-9) xm.segment<3>(Idx::q) *= l_nom / lq;
    return xm;
  };
  // Slack intervals of the elastic cable: counted, timed; a flight fails with `slack` only when
  // one lasts longer than simulation.max_slack_duration (it did not recover).
  int slack_events = 0;
  double slack_total = 0.0, slack_longest = 0.0, slack_since = -1.0;
  for (; k <= max_steps; ++k) {
    const double t = truth.time();
    if (command_deadline_passed()) {  // --time-limit: stop, keep what was flown
      status = Status::TimeLimit;
      message = fmt::format("stopped at t = {:.2f} s: the command's time limit ({} s, --time-limit) was reached", t,
                            command_time_limit());
      break;
    }
    if (k % per_replan == 0) {
      const State xm = measured();
      const auto t0 = Clock::now();
      plan::Plan p = planner.plan(xm, sc.goal_load, t, active_plan.valid() ? &active_plan : nullptr);
      const double ms = ms_between(t0, Clock::now());
      plan_ms.push_back(ms);
      plan_t.push_back(t);
      plan_status[std::string(to_string(p.info.status))]++;
      // Use a plan only if it satisfies the planner's constraints (never fly a violating plan).
      if (std::isfinite(p.info.max_violation) && p.info.max_violation <= 10 * sc.planner.constraint_tol &&
          p.info.status != Status::NumericalError) {
        pending_plan = std::move(p);
        control::make_reference(mdl, pending_plan, 0.01, pending_ref);
        double latency = 0.0;
        if (ss.model_planner_delay) latency = ss.planner_latency >= 0 ? ss.planner_latency : 1e-3 * ms;
        pending_at = t + latency;
      }
    }
    if (pending_at >= 0.0 && t + 1e-9 >= pending_at) {
      std::swap(active_plan, pending_plan);
      std::swap(active_ref, pending_ref);
      mpc.set_reference(&active_ref);
      pending_at = -1.0;
    }
    if (k % per_control == 0) {
      const State xm = measured();
      const auto t0 = Clock::now();
      control::MpcStepInfo mi;
      u = mpc.step(t, xm, &mi);
      mpc_status[control::to_string(mi.status)]++;
      mpc_tension_floor += mi.tension_floor;
      mpc_ms.push_back(ms_between(t0, Clock::now()));
      mpc_t.push_back(t);
      truth.command(t, setpoint_from_tilt(u(0), u(1), u(2), 0.0));
      // Record the truth state and the reference being tracked.
      const TruthState& ts = truth.state();
      r.trajectory.t.push_back(t);
      r.trajectory.load_position.push_back(ts.load_position);
      r.trajectory.load_velocity.push_back(ts.load_velocity);
      auto& v = r.trajectory.vehicles[0];
      v.position.push_back(ts.vehicle_position());
      v.velocity.push_back(ts.vehicle_velocity());
      v.attitude.push_back(ts.attitude);
      v.thrust.push_back(truth.actuation().thrust);
      const double T = truth.tension(ext);
      r.trajectory.cables[0].tension.push_back(T * ts.cable / ts.cable.norm());
      State xr;
      Input ur;
      active_ref.sample(t, xr, ur);
      push_model_sample(ref_tr, mdl, t, xr, ur);
      const Vec3 el = ts.load_position - xr.segment<3>(Idx::xL);
      const Vec3 ev = ts.vehicle_position() - model::SlungFirstOrder::vehicle_position(xr);
      err_l2 += el.squaredNorm();
      err_v2 += ev.squaredNorm();
      err_l_axis2 += el.cwiseAbs2();
      err_v_axis2 += ev.cwiseAbs2();
      const auto c = cc.obstacles(ts.load_position, ts.vehicle_position(), ts.attitude, per.data());
      for (std::size_t j = 0; j < per.size(); ++j) worst[j] = std::min(worst[j], per[j]);
      minc.vehicle = std::min(minc.vehicle, c.vehicle);
      minc.cable = std::min(minc.cable, c.cable);
      minc.load = std::min(minc.load, c.load);
      clr_t.push_back(t);
      clr_v.push_back(c.vehicle);
      clr_c.push_back(c.cable);
      clr_l.push_back(c.load);
      max_cable_angle = std::max(max_cable_angle, std::acos(std::clamp(ts.cable.normalized().z(), -1.0, 1.0)));
      const double fl = cc.floor_clearance(ts.load_position, ts.vehicle_position(), ts.attitude);
      min_floor = std::min(min_floor, fl);
      if (!ts.load_position.allFinite() || (ts.load_position - sc.goal_load).norm() > 100.0) {
        status = Status::Diverged;
        message = fmt::format("state diverged at t = {:.2f} s", t);
        break;
      }
      if ((!sc.obstacles.empty() && std::min({c.vehicle, c.cable, c.load}) < 0.0) || fl < 0.0) {
        status = Status::Collision;
        message = fmt::format("collision at t = {:.2f} s (vehicle {:.3f} m, cable {:.3f} m, load {:.3f} m, floor {:.3f} m)",
                              t, c.vehicle, c.cable, c.load, fl);
        break;
      }
      if (slack_since >= 0.0 && t - slack_since > ss.max_slack_duration) {
        status = Status::Slack;
        message = fmt::format("cable slack from t = {:.2f} s for more than {:.2f} s (simulation.max_slack_duration)",
                              slack_since, ss.max_slack_duration);
        break;
      }
      const bool at_goal = (ts.load_position - sc.goal_load).norm() < ss.goal_tolerance &&
                           ts.load_velocity.norm() < ss.goal_speed_tolerance;
      if (at_goal && reached_since < 0) reached_since = t;
      if (!at_goal) reached_since = -1.0;
      if (reached_since >= 0 && t - reached_since >= 0.5) {
        status = Status::Reached;
        message = fmt::format("goal reached at t = {:.2f} s and held for 0.5 s", reached_since);
        break;
      }
    }
    ext.vehicle = wind.advance(h);
    const TruthStepInfo si = truth.step(ext);
    step_min_tension = std::min(step_min_tension, si.min_tension);
    min_tension = std::min(min_tension, std::max(0.0, si.min_tension));
    if (si.min_tension < 0.0) {
      if (slack_since < 0.0) {
        slack_since = truth.time() - h;
        ++slack_events;
      }
      slack_total += h;
      slack_longest = std::max(slack_longest, truth.time() - slack_since);
    } else {
      slack_since = -1.0;
    }
  }
  if (status == Status::NotReached)
    message = fmt::format("goal not reached within {:.1f} s (load {:.2f} m from the goal)", ss.duration,
                          (truth.state().load_position - sc.goal_load).norm());
  r.status = status;
  r.message = message;
  r.reference = std::move(ref_tr);
  const double n = std::max<double>(1.0, static_cast<double>(r.trajectory.size()));
  SingleSimMetrics& m = r.metrics.emplace<SingleSimMetrics>();
  m.load_rmse = std::sqrt(err_l2 / n);
  m.vehicle_rmse = std::sqrt(err_v2 / n);
  m.load_rmse_axis = (err_l_axis2 / n).cwiseSqrt();
  m.vehicle_rmse_axis = (err_v_axis2 / n).cwiseSqrt();
  m.min_clearance = single_clearances(sc, minc, worst);
  m.min_floor_clearance = min_floor;
  m.min_cable_tension = min_tension;
  m.taut = slack_events == 0;
  m.slack = {slack_events, slack_total, slack_longest};
  m.cable_model = {truth.cable().stiffness, truth.cable().damping, truth.cable().rest_length};
  m.max_cable_angle_deg = max_cable_angle * 180.0 / M_PI;
  m.goal_reached = status == Status::Reached;
  m.final_goal_distance = (truth.state().load_position - sc.goal_load).norm();
  m.flight_time = truth.time();
  m.replans = plan_ms.size();
  m.planner_status_counts = plan_status;
  m.mpc_status_counts = mpc_status;
  m.mpc_tension_floor_steps = mpc_tension_floor;
  m.seed = seed;
  r.timing = SingleSimTiming{summarize(plan_ms), summarize(mpc_ms)};
  r.extras.timing_series = TimingSeries{{std::move(plan_t), std::move(plan_ms)}, {std::move(mpc_t), std::move(mpc_ms)}};
  if (!sc.obstacles.empty())
    r.extras.clearance_series = ClearanceSeries{std::move(clr_t), std::move(clr_v), std::move(clr_c), std::move(clr_l)};
  r.extras.safety_ellipsoids = safety_extras(sc);
  r.extras.tension_bounds = TensionBounds{0.0, std::nullopt};  // no upper bound
  return r;
}

nlohmann::json bench_single(const Scenario& sc, int repeats) {
  plan::Planner planner(sc);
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
    const plan::Plan c = plan::plan_to_goal(sc, x0, sc.goal_load);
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
  control::Mpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  mpc.set_reference(&ref);
  Rng rng(1, 7);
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

}  // namespace slung::sim
