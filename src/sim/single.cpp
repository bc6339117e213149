// Single-vehicle closed-loop simulation (seed Section 4.1) on the harness of slung/sim/closed_loop.hpp,
// and the trajectory conversion and dense check that the jobs (slung/jobs/single.hpp) also use.
#include "slung/sim/single.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "slung/control/mpc.hpp"
#include "slung/core/stats.hpp"
#include "slung/control/reference.hpp"
#include "slung/geometry/clearance.hpp"
#include "slung/plan/near_obstacles.hpp"
#include "slung/plan/planner.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/closed_loop.hpp"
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

Quat tilt_quat(double roll, double pitch) {
  return Quat(Eigen::AngleAxisd(pitch, Vec3::UnitY()) * Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

// What the closed loop and the trajectories need of each planning model: the vehicle's attitude
// (zero yaw) and thrust at (x, u), the model state from a measurement (the sensor model measures
// the first-order layout: roll~, pitch~ in the last two entries), and the setpoint of an input.
Quat attitude_of(const model::SlungFirstOrder&, const State& x, const Input&) {
  return tilt_quat(x(Idx::roll), x(Idx::pitch));
}
Quat attitude_of(const model::SlungTimeDelay& m, const State& x, const Input& u) {
  Vec3 n;
  m.thrust_axis(x, &u, n, nullptr, nullptr);
  double roll, pitch;
  model::roll_pitch_from_direction(n, roll, pitch);
  return tilt_quat(roll, pitch);
}
double thrust_of(const model::SlungFirstOrder&, const State&, const Input& u) { return u(model::UIdx::f); }
double thrust_of(const model::SlungTimeDelay&, const State& x, const Input& u) {
  return model::SlungTimeDelay::force(x, u).norm();
}
// The model state from a measurement: the first-order model's is the measurement itself.
template <class M>
struct ModelEstimator {
  explicit ModelEstimator(const M&) {}
  State operator()(const State& measured) const { return measured; }
  void commanded(const Input&, double) {}
};
// The time-delay model's Pade states x_F are not physical: they are the internal state of the
// delay's approximant, driven by the commanded force alone (x_F' = a (u_xy - x_F)), so the
// controller integrates them exactly from its own commands (zero-order hold) and takes the rest of
// the state from the measurement.
template <>
struct ModelEstimator<model::SlungTimeDelay> {
  explicit ModelEstimator(const model::SlungTimeDelay& m) : a(2.0 / m.params().delay) {}
  double a;
  double fx = 0.0, fy = 0.0;
  State operator()(const State& measured) const {
    State x = measured;
    x(model::TdIdx::Fx) = fx;
    x(model::TdIdx::Fy) = fy;
    return x;
  }
  /// u is applied for the next h seconds.
  void commanded(const Input& u, double h) {
    const double k = 1.0 - std::exp(-a * h);
    fx += k * (u.x() - fx);
    fy += k * (u.y() - fy);
  }
};
AttitudeSetpoint setpoint_of(const model::SlungFirstOrder&, const Input& u) {
  return setpoint_from_tilt(u(0), u(1), u(2), 0.0);
}
AttitudeSetpoint setpoint_of(const model::SlungTimeDelay&, const Input& u) {
  const double f = u.norm();
  double roll = 0.0, pitch = 0.0;
  if (f > 1e-9) model::roll_pitch_from_direction(u / f, roll, pitch);
  return setpoint_from_tilt(f, roll, pitch, 0.0);
}

template <class M>
void push_model_sample(Trajectory& tr, const M& m, double t, const State& x, const Input& u) {
  push_load(tr, t, x.segment<3>(Idx::xL), x.segment<3>(Idx::vL));
  const Vec3 q = x.segment<3>(Idx::q);
  push_vehicle(tr, 0, M::vehicle_position(x), M::vehicle_velocity(x), attitude_of(m, x, u), thrust_of(m, x, u),
               m.tension(x, u) * q / q.norm());
}

std::optional<double> opt_num(bool present, double v) { return present ? std::optional<double>(v) : std::nullopt; }

/// min_clearance of the single-vehicle metrics: null without obstacles; per obstacle the worst of
/// vehicle, cable and load (`worst` holds three values per obstacle) of those reported
/// (geometry::reported: the named ones and those within 2 m).
SingleClearances single_clearances(const Scenario& sc, const geometry::Clearance& minc, const std::vector<double>& worst) {
  const bool has_obs = !sc.obstacles.empty() || sc.point_map != nullptr;
  SingleClearances c;
  c.vehicle = opt_num(has_obs, minc.vehicle);
  c.cable = opt_num(has_obs, minc.cable);
  c.load = opt_num(has_obs, minc.load);
  for (std::size_t j = 0; j < sc.obstacles.size(); ++j)
    if (geometry::reported(sc, j, std::min({worst[3 * j], worst[3 * j + 1], worst[3 * j + 2]})))
      c.per_obstacle.push_back({j, sc.obstacles[j].name, worst[3 * j], worst[3 * j + 1], worst[3 * j + 2]});
  return c;
}

}  // namespace

template <class M>
Trajectory to_trajectory(const M& m, double t0, double dt, const std::vector<State>& x, const std::vector<Input>& u) {
  Trajectory tr = empty_trajectory(1);
  for (std::size_t i = 0; i < x.size(); ++i)
    push_model_sample(tr, m, t0 + dt * static_cast<double>(i), x[i], u[std::min(i, u.size() - 1)]);
  return tr;
}
template Trajectory to_trajectory(const model::SlungFirstOrder&, double, double, const std::vector<State>&,
                                  const std::vector<Input>&);
template Trajectory to_trajectory(const model::SlungTimeDelay&, double, double, const std::vector<State>&,
                                  const std::vector<Input>&);

SingleCheck check_single(const Scenario& sc, const Trajectory& tr) {
  SingleCheck out;
  geometry::ClearanceChecker cc(sc);
  const bool n_obs = !sc.obstacles.empty() || sc.point_map != nullptr;  // anything to collide with
  std::vector<double> worst;
  const auto& veh = tr.vehicles.at(0);
  const geometry::Clearance minc = cc.trajectory(tr.load_position, veh.position, veh.attitude, worst);
  double floor_min = 1e9, tension_min = 1e9, tilt_max = 0.0, f_min = 1e9, f_max = -1e9, cable_angle_max = 0.0;
  for (std::size_t i = 0; i < tr.size(); ++i) {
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

namespace {

template <class M>
Result fly_single_with(const Scenario& sc_in, std::uint64_t seed) {
  Scenario sc = sc_in;
  sc.simulation.seed = seed;
  const SimulationSettings& ss = sc.simulation;
  ElasticSlungTruthModel truth = ElasticSlungTruthModel::from(sc);
  // On a map or a large scene, the replanner plans on the obstacles near the path (gathered by a
  // complete plan first, plan::plan_to_goal_near); the checks measure every obstacle and the map.
  Scenario plan_sc;
  const bool near = sc.point_map || sc.obstacles.size() > plan::kNearObstaclesFrom;
  if (near) (void)plan::plan_to_goal_near<M>(sc, M::from(sc).rest_state(sc.start_load), sc.goal_load, &plan_sc);
  plan::BasicPlanner<M> planner(near ? plan_sc : sc);
  planner.set_time_budget(0.0);
  control::BasicMpc<M> mpc(sc);
  mpc.set_goal(sc.goal_load);
  WindModel wind(ss, seed);
  SensorModel sensor(ss, seed);
  geometry::ClearanceChecker cc(sc);
  const auto& mdl = planner.model();

  truth.reset(TruthState::at_rest(sc.start_load, truth.params().cable_length), truth.hover_setpoint());
  const double h = truth.dt();
  TickSchedule sched;
  sched.per_control = std::max(1, static_cast<int>(std::lround(1.0 / (ss.control_rate * h))));
  sched.per_replan = std::max(1, static_cast<int>(std::lround(1.0 / (ss.replan_rate * h))));
  sched.max_steps = static_cast<long long>(std::ceil(ss.duration / h));

  // Active and pending plans (a plan takes effect after the planner's latency).
  plan::Plan active_plan, pending_plan;
  control::Reference active_ref, pending_ref;
  double pending_at = -1.0;
  const State rest_start = mdl.rest_state(sc.start_load);
  active_ref.t0 = 0.0;
  active_ref.x.assign(2, rest_start);
  active_ref.u.assign(2, mdl.hover_input());
  mpc.set_reference(&active_ref);

  FlightRecord rec(1);
  std::vector<double> plan_ms, mpc_ms, plan_t, mpc_t, clr_t, clr_v, clr_c, clr_l;
  std::map<std::string, int> plan_status;
  std::map<std::string, int> mpc_status{{"converged", 0}, {"iteration_limit", 0}, {"stalled", 0}, {"fallback", 0}};
  int mpc_tension_floor = 0;
  double min_tension = 1e9, min_floor = 1e9, max_cable_angle = 0.0;
  SquaredError err_l, err_v;
  geometry::Clearance minc;
  std::vector<double> per(3 * sc.obstacles.size()), worst(3 * sc.obstacles.size(), 1e9);
  GoalHold goal;
  goal.goal = sc.goal_load;
  goal.tolerance = ss.goal_tolerance;
  goal.speed_tolerance = ss.goal_speed_tolerance;
  goal.hold = 0.5;
  Input u = mdl.hover_input();
  ModelEstimator<M> estimator(mdl);
  ExternalForces ext;
  double step_min_tension = 1e9;
  // The planning model's cable has the nominal length: the measured cable direction at that length
  // (the elastic truth cable is stretched by ~1 mm, and shorter while slack).
  const double l_nom = sc.cable.length;
  auto measured = [&]() {
    State xm = sensor.measure(truth.state());
    const double lq = xm.segment<3>(Idx::q).norm();
    if (lq > 1e-9) xm.segment<3>(Idx::q) *= l_nom / lq;
    return estimator(xm);
  };
  // Slack intervals of the elastic cable: counted, timed; a flight fails with `slack` only when
  // one lasts longer than simulation.max_slack_duration (it did not recover).
  int slack_events = 0;
  double slack_total = 0.0, slack_longest = 0.0, slack_since = -1.0;
  // The last control tick's clearances (for the checks after recording).
  geometry::Clearance c;
  double fl = 0.0;
  LoopEnd end = run_closed_loop(sched, goal, rec, LoopHooks{
    .time = [&] { return truth.time(); },
    .replan =
        [&](double t) {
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
        },
    .latch =
        [&](double t) {
          if (pending_at >= 0.0 && t + 1e-9 >= pending_at) {
            std::swap(active_plan, pending_plan);
            std::swap(active_ref, pending_ref);
            mpc.set_reference(&active_ref);
            pending_at = -1.0;
          }
        },
    .control =
        [&](double t) {
          const State xm = measured();
          const auto t0 = Clock::now();
          control::MpcStepInfo mi;
          u = mpc.step(t, xm, &mi);
          estimator.commanded(u, 1.0 / ss.control_rate);
          mpc_status[control::to_string(mi.status)]++;
          mpc_tension_floor += mi.tension_floor;
          mpc_ms.push_back(ms_between(t0, Clock::now()));
          mpc_t.push_back(t);
          truth.command(t, setpoint_of(mdl, u));
          // Record the truth state and the reference being tracked. A non-finite state is not
          // measured (its clearances are undefined): the check ends the flight as diverged.
          const TruthState& ts = truth.state();
          if (!ts.load_position.allFinite() || !ts.vehicle_position().allFinite() || !ts.attitude.coeffs().allFinite())
            return;
          push_load(rec.flown, t, ts.load_position, ts.load_velocity);
          const double T = truth.tension(ext);
          push_vehicle(rec.flown, 0, ts.vehicle_position(), ts.vehicle_velocity(), ts.attitude,
                       truth.actuation().thrust, T * ts.cable / ts.cable.norm());
          State xr;
          Input ur;
          active_ref.sample(t, xr, ur);
          push_model_sample(rec.reference, mdl, t, xr, ur);
          err_l.add(ts.load_position - xr.segment<3>(Idx::xL));
          err_v.add(ts.vehicle_position() - M::vehicle_position(xr));
          c = cc.obstacles(ts.load_position, ts.vehicle_position(), ts.attitude, per.data());
          for (std::size_t j = 0; j < per.size(); ++j) worst[j] = std::min(worst[j], per[j]);
          minc.vehicle = std::min(minc.vehicle, c.vehicle);
          minc.cable = std::min(minc.cable, c.cable);
          minc.load = std::min(minc.load, c.load);
          clr_t.push_back(t);
          clr_v.push_back(c.vehicle);
          clr_c.push_back(c.cable);
          clr_l.push_back(c.load);
          max_cable_angle = std::max(max_cable_angle, std::acos(std::clamp(ts.cable.normalized().z(), -1.0, 1.0)));
          fl = cc.floor_clearance(ts.load_position, ts.vehicle_position(), ts.attitude);
          min_floor = std::min(min_floor, fl);
        },
    .check = [&](double t) -> std::optional<LoopEnd> {
      const TruthState& ts = truth.state();
      if (!ts.load_position.allFinite() || !ts.vehicle_position().allFinite() || !ts.attitude.coeffs().allFinite() ||
          (ts.load_position - sc.goal_load).norm() > 100.0)
        return LoopEnd{Status::Diverged, fmt::format("state diverged at t = {:.2f} s", t)};
      if (((!sc.obstacles.empty() || sc.point_map) && std::min({c.vehicle, c.cable, c.load}) < 0.0) || fl < 0.0)
        return LoopEnd{Status::Collision,
                       fmt::format("collision at t = {:.2f} s (vehicle {:.3f} m, cable {:.3f} m, load {:.3f} m, floor {:.3f} m)",
                                   t, c.vehicle, c.cable, c.load, fl)};
      if (slack_since >= 0.0 && t - slack_since > ss.max_slack_duration)
        return LoopEnd{Status::Slack,
                       fmt::format("cable slack from t = {:.2f} s for more than {:.2f} s (simulation.max_slack_duration)",
                                   slack_since, ss.max_slack_duration)};
      return std::nullopt;
    },
    .advance =
        [&](double) {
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
        },
  });
  const Status status = end.status;
  if (status == Status::NotReached)
    end.message = not_reached_message(ss.duration, (truth.state().load_position - sc.goal_load).norm());
  Result r;
  r.system = "single";
  r.command = "simulate";
  r.status = status;
  r.message = std::move(end.message);
  const double n = rec.samples();
  r.trajectory = std::move(rec.flown);
  r.reference = std::move(rec.reference);
  SingleSimMetrics& m = r.metrics.emplace<SingleSimMetrics>();
  m.load_rmse = err_l.rms(n);
  m.vehicle_rmse = err_v.rms(n);
  m.load_rmse_axis = err_l.rms_axis(n);
  m.vehicle_rmse_axis = err_v.rms_axis(n);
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
  if (!sc.obstacles.empty() || sc.point_map)
    r.extras.clearance_series = ClearanceSeries{std::move(clr_t), std::move(clr_v), std::move(clr_c), std::move(clr_l)};
  r.extras.safety_ellipsoids = safety_ellipsoids(sc);
  r.extras.tension_bounds = TensionBounds{0.0, std::nullopt};  // no upper bound
  return r;
}

}  // namespace

Result fly_single(const Scenario& sc, std::uint64_t seed) {
  return sc.vehicle.attitude_model == AttitudeModel::TimeDelay ? fly_single_with<model::SlungTimeDelay>(sc, seed)
                                                               : fly_single_with<model::SlungFirstOrder>(sc, seed);
}

}  // namespace slung::sim
