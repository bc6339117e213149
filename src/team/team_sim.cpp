// Team closed-loop simulator (on the harness of slung/sim/closed_loop.hpp) and formation baseline,
// see include/slung/team/team_sim.hpp and docs/team_control.md.
#include "slung/team/team_sim.hpp"
#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/map/point_map.hpp"
#include "slung/sim/closed_loop.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/team/formation_baseline.hpp"
#include "slung/team/team_planner.hpp"

namespace slung::team {

namespace {

constexpr int kNv = 13;  // packed vehicle state: p v quat Omega
constexpr int kLoad = 6;

Trajectory empty_like(int n) { return sim::empty_trajectory(static_cast<std::size_t>(n)); }

// Thrust and zero-yaw attitude of the thrust vector F [N] (F along body z).
void thrust_attitude(const Vec3& F, double& thrust, Quat& attitude) {
  thrust = F.norm();
  double roll_t = 0.0, pitch_t = 0.0;
  sim::tilt_from_direction(F / thrust, roll_t, pitch_t);
  attitude = sim::quat_from_zyx(roll_t, pitch_t, 0.0);  // yaw 0: ZYX angles = yaw-compensated tilt
}

}  // namespace

// ---- cable -----------------------------------------------------------------------------------

// ---- truth model -----------------------------------------------------------------------------

TeamTruthModel::TeamTruthModel(const TeamTruthParams& p, const sim::AttitudeControllerParams& ctrl,
                               const SimulationSettings& s, double rate_hz)
    : p_(p), h_(1.0 / rate_hz) {
  const int n = p.count();
  if (n < 2) throw InvalidInput("vehicles.count", fmt::format("team simulator needs >= 2 vehicles, got {}", n));
  if (!(rate_hz >= 1000.0))
    throw InvalidInput(settings::key_of(&SimulationSettings::truth_rate), fmt::format("must be >= 1000 Hz, got {}", rate_hz));
  if (!(p.load_mass > 0)) throw InvalidInput("load.mass", "must be positive");
  if (!(p.cable.rest_length > 0) || !(p.cable.stiffness > 0) || !(p.cable.damping >= 0))
    throw InvalidInput("cable", "rest length and stiffness must be positive, damping non-negative");
  for (int i = 0; i < n; ++i) {
    bodies_.emplace_back(p.vehicle_mass[static_cast<std::size_t>(i)], p.inertia, p.gravity);
    fc_.emplace_back(ctrl, p.inertia, s);
  }
  u_.assign(static_cast<std::size_t>(n), sim::Actuation{});
  taut_.assign(static_cast<std::size_t>(n), 1);
  const int nx = kLoad + kNv * n;
  x_ = k1_ = k2_ = k3_ = k4_ = tmp_ = Eigen::VectorXd::Zero(nx);
}

void TeamTruthModel::reset(const Vec3& xl, const Vec3& vl, const std::vector<sim::RigidBodyState>& veh,
                           const std::vector<sim::AttitudeSetpoint>& initial, double t0) {
  const int n = count();
  if (static_cast<int>(veh.size()) != n || static_cast<int>(initial.size()) != n)
    throw InvalidInput("vehicles", "reset needs one state and one setpoint per vehicle");
  t0_ = t0;
  k_ = 0;
  slack_events_ = 0;
  x_.segment<3>(0) = xl;
  x_.segment<3>(3) = vl;
  for (int i = 0; i < n; ++i) {
    const int o = kLoad + kNv * i;
    const auto& v = veh[static_cast<std::size_t>(i)];
    const Quat q = v.attitude.normalized();
    x_.segment<3>(o) = v.position;
    x_.segment<3>(o + 3) = v.velocity;
    x_.segment<4>(o + 6) << q.w(), q.x(), q.y(), q.z();
    x_.segment<3>(o + 10) = v.body_rate;
    fc_[static_cast<std::size_t>(i)].reset(initial[static_cast<std::size_t>(i)], t0);
    u_[static_cast<std::size_t>(i)] = fc_[static_cast<std::size_t>(i)].held();
    bool t = false;
    cable_force(i, &t);
    taut_[static_cast<std::size_t>(i)] = t;
  }
}

namespace {
// Vehicle block [p v quat_wxyz Omega] of the packed team state starting at offset o.
sim::RigidBodyState unpack_vehicle(const Eigen::VectorXd& x, int o) {
  sim::RigidBodyState s;
  s.position = x.segment<3>(o);
  s.velocity = x.segment<3>(o + 3);
  s.attitude = Quat(x(o + 6), x(o + 7), x(o + 8), x(o + 9));
  s.body_rate = x.segment<3>(o + 10);
  return s;
}
}  // namespace

sim::RigidBodyState TeamTruthModel::vehicle(int i) const { return unpack_vehicle(x_, kLoad + kNv * i); }

Vec3 TeamTruthModel::cable_force(int i, bool* taut) const {
  const int o = kLoad + kNv * i;
  return sim::cable_force(p_.cable, x_.segment<3>(o), x_.segment<3>(o + 3), x_.segment<3>(0), x_.segment<3>(3), taut);
}

void TeamTruthModel::derivative(const Eigen::VectorXd& x, const Vec3* vf, const Vec3& lf, Eigen::VectorXd& xd) const {
  const int n = count();
  const Vec3 xl = x.segment<3>(0), vl = x.segment<3>(3);
  Vec3 fl = lf - p_.load_mass * p_.gravity * Vec3::UnitZ();
  for (int i = 0; i < n; ++i) {
    const int o = kLoad + kNv * i;
    const sim::RigidBodyState s = unpack_vehicle(x, o);
    const Vec3 T = sim::cable_force(p_.cable, s.position, s.velocity, xl, vl);
    fl += T;
    const Vec3 ext = vf[i] - T;
    const sim::RigidBodyDerivative d = bodies_[static_cast<std::size_t>(i)].derivative(s, u_[static_cast<std::size_t>(i)], ext);
    xd.segment<3>(o) = d.velocity;
    xd.segment<3>(o + 3) = d.acceleration;
    xd.segment<4>(o + 6) = d.attitude_rate;
    xd.segment<3>(o + 10) = d.angular_acceleration;
  }
  xd.segment<3>(0) = vl;
  xd.segment<3>(3) = fl / p_.load_mass;
}

int TeamTruthModel::step(const Vec3* vf, const Vec3& lf) {
  const int n = count();
  const double t = time();
  for (int i = 0; i < n; ++i) {
    const sim::RigidBodyState s = vehicle(i);
    u_[static_cast<std::size_t>(i)] = fc_[static_cast<std::size_t>(i)].actuation(t, s.attitude, s.body_rate);
  }
  const double h = h_;
  derivative(x_, vf, lf, k1_);
  tmp_.noalias() = x_ + 0.5 * h * k1_;
  derivative(tmp_, vf, lf, k2_);
  tmp_.noalias() = x_ + 0.5 * h * k2_;
  derivative(tmp_, vf, lf, k3_);
  tmp_.noalias() = x_ + h * k3_;
  derivative(tmp_, vf, lf, k4_);
  x_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  ++k_;
  int new_slack = 0;
  for (int i = 0; i < n; ++i) {
    const int o = kLoad + kNv * i;
    x_.segment<4>(o + 6).normalize();
    bool t_now = false;
    cable_force(i, &t_now);
    auto& was = taut_[static_cast<std::size_t>(i)];
    if (was && !t_now) ++new_slack;
    was = t_now;
  }
  slack_events_ += new_slack;
  return new_slack;
}

// ---- references ------------------------------------------------------------------------------

TeamReference make_team_reference(const Trajectory& plan, double m, double g) {
  TeamReference r;
  r.trajectory = plan;
  if (plan.size() >= 2) r.dt = plan.t[1] - plan.t[0];
  const std::size_t n = plan.vehicles.size();
  if (plan.size() == 0 || n < 2 || plan.cables.size() != n)
    throw InvalidInput("reference", "team reference needs >= 2 vehicles with cables and at least one sample");
  r.acceleration.assign(n, std::vector<Vec3>(plan.size()));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t s = 0; s < plan.size(); ++s) {
      const auto& v = plan.vehicles[i];
      const Vec3 F = v.thrust[s] * (v.attitude[s].normalized() * Vec3::UnitZ());
      r.acceleration[i][s] = (F - plan.cables[i].tension[s]) / m - g * Vec3::UnitZ();  // seed (3.1)
    }
  return r;
}

VehicleReference TeamReference::at(int i, double t) const {
  const std::size_t N = trajectory.size();
  const double u = std::clamp((t - trajectory.t.front()) / dt, 0.0, static_cast<double>(N - 1));
  const std::size_t s0 = std::min(static_cast<std::size_t>(u), N - 1), s1 = std::min(s0 + 1, N - 1);
  const double a = u - static_cast<double>(s0);
  const auto& v = trajectory.vehicles[static_cast<std::size_t>(i)];
  const auto& acc = acceleration[static_cast<std::size_t>(i)];
  const auto& T = trajectory.cables[static_cast<std::size_t>(i)].tension;
  VehicleReference r;
  r.position = (1 - a) * v.position[s0] + a * v.position[s1];
  r.velocity = (1 - a) * v.velocity[s0] + a * v.velocity[s1];
  r.acceleration = (1 - a) * acc[s0] + a * acc[s1];
  r.cable_force = -((1 - a) * T[s0] + a * T[s1]);
  if (s0 == N - 1) {  // held after the end: at rest
    r.velocity.setZero();
    r.acceleration.setZero();
  }
  return r;
}

namespace {

// Fills velocity (central differences), thrust and attitude of the vehicles from their positions
// and the tensions: F = m (a + g e3) + T_i.
void complete_vehicles(Trajectory& tr, double m, double g) {
  const std::size_t N = tr.size();
  const double dt = N >= 2 ? tr.t[1] - tr.t[0] : 0.01;
  for (std::size_t i = 0; i < tr.vehicles.size(); ++i) {
    auto& v = tr.vehicles[i];
    v.velocity.assign(N, Vec3::Zero());
    for (std::size_t s = 1; s + 1 < N; ++s) v.velocity[s] = (v.position[s + 1] - v.position[s - 1]) / (2 * dt);
    v.attitude.assign(N, Quat::Identity());
    v.thrust.assign(N, 0.0);
    for (std::size_t s = 0; s < N; ++s) {
      Vec3 a = Vec3::Zero();
      if (s >= 1 && s + 1 < N) a = (v.velocity[s + 1] - v.velocity[s - 1]) / (2 * dt);
      const Vec3 F = m * (a + g * Vec3::UnitZ()) + tr.cables[i].tension[s];
      thrust_attitude(F, v.thrust[s], v.attitude[s]);
    }
  }
}

}  // namespace

Trajectory formation_static_trajectory(const Scenario& sc, const Trajectory& plan) {
  const std::size_t n = plan.vehicles.size(), N = plan.size();
  if (n < 2 || N == 0) throw InvalidInput("reference", "formation baseline needs a team plan");
  const double l = sc.cable.length, r_max = 0.95 * l;
  Trajectory tr = empty_like(static_cast<int>(n));
  tr.t = plan.t;
  tr.load_position = plan.load_position;
  tr.load_velocity = plan.load_velocity;
  std::vector<Vec3> off(n);
  for (std::size_t s = 0; s < N; ++s) {
    const Vec3& xl = plan.load_position[s];
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      off[i] = plan.vehicles[i].position[s] - xl;
      c += off[i].head<2>();
    }
    c /= static_cast<double>(n);
    double sum_qz = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector2d o = off[i].head<2>() - c;  // centroid above the load
      if (o.norm() > r_max) o *= r_max / o.norm();
      off[i] = Vec3(o.x(), o.y(), std::sqrt(l * l - o.squaredNorm()));
      sum_qz += off[i].z() / l;
    }
    const double T = sc.load.mass * sc.gravity / sum_qz;  // static shares
    for (std::size_t i = 0; i < n; ++i) {
      tr.vehicles[i].position.push_back(xl + off[i]);
      tr.cables[i].tension.push_back(T * off[i] / l);
    }
  }
  complete_vehicles(tr, sc.vehicle.mass, sc.gravity);
  return tr;
}

Trajectory hover_trajectory(const Scenario& sc, const Vec3& xl, double elevation, double duration) {
  const int n = sc.team.count;
  const double l = sc.cable.length;
  const std::size_t N = static_cast<std::size_t>(std::lround(duration / 0.01)) + 1;
  Trajectory tr = empty_like(n);
  const double T = sc.load.mass * sc.gravity / (n * std::sin(elevation));
  for (std::size_t s = 0; s < N; ++s) {
    tr.t.push_back(0.01 * static_cast<double>(s));
    tr.load_position.push_back(xl);
    tr.load_velocity.push_back(Vec3::Zero());
    for (int i = 0; i < n; ++i) {
      const double az = 2.0 * M_PI * i / n;
      const Vec3 q(std::cos(elevation) * std::cos(az), std::cos(elevation) * std::sin(az), std::sin(elevation));
      tr.vehicles[static_cast<std::size_t>(i)].position.push_back(xl + l * q);
      tr.cables[static_cast<std::size_t>(i)].tension.push_back(T * q);
    }
  }
  complete_vehicles(tr, sc.vehicle.mass, sc.gravity);
  return tr;
}

// ---- closed loop -----------------------------------------------------------------------------

Result fly_team(const Scenario& sc, const Trajectory& reference, std::uint64_t seed, const TeamSimSettings& st) {
  const SimulationSettings& ss0 = sc.simulation;
  const int n = static_cast<int>(reference.vehicles.size());
  if (n != sc.team.count) throw InvalidInput("reference", "vehicle count differs from vehicles.count");
  const TeamReference ref = make_team_reference(reference, sc.vehicle.mass, sc.gravity);
  const double tf = ref.duration();

  // Disturbances: realistic defaults where the scenario does not give the key (an explicit 0 in
  // the scenario means off; a Scenario built in code counts as "given" only with the flag set).
  SimulationSettings ss = ss0;
  if (!ss.wind_gust_std_given && ss.wind_gust_std == 0.0) ss.wind_gust_std = st.default_gust_std;
  if (!ss.mass_mismatch_given && ss.mass_mismatch == 0.0) ss.mass_mismatch = st.default_mass_mismatch;
  settings::validate(ss);

  // Cable model from the plan's initial tensions.
  double T0 = 0.0;
  for (int i = 0; i < n; ++i) T0 += reference.cables[static_cast<std::size_t>(i)].tension[0].norm() / n;
  if (!(st.cable.static_stretch > 0) || !(T0 > 0)) throw InvalidInput("cable", "static stretch and initial tension must be positive");
  const double share = sc.load.mass / n, mu = share * sc.vehicle.mass / (share + sc.vehicle.mass);
  TeamTruthParams tp;
  tp.load_mass = sc.load.mass * (1.0 + ss.mass_mismatch);
  tp.vehicle_mass.assign(static_cast<std::size_t>(n), sc.vehicle.mass * (1.0 + ss.mass_mismatch));
  tp.inertia = sc.vehicle.inertia;
  tp.gravity = sc.gravity;
  tp.cable = sim::cable_from_static_stretch(sc.cable.length, T0, mu, st.cable.static_stretch, st.cable.damping_ratio);
  sim::AttitudeControllerParams ac;
  ac.thrust_min = sc.vehicle.thrust_min;
  ac.thrust_max = sc.vehicle.thrust_max;
  const double rate = std::max(ss.truth_rate, st.min_truth_rate);
  TeamTruthModel truth(tp, ac, ss, rate);
  const double h = truth.dt();
  const int per_control = std::max(1, static_cast<int>(std::lround(rate / ss.control_rate)));
  const double dt_c = per_control * h;

  // Controllers (nominal masses: each vehicle knows only its own model).
  DobControllerGains gains = st.gains;
  if (gains.lead_xy < 0) gains.lead_xy = ss.setpoint_delay + 1.0 / std::abs(sc.vehicle.attitude_a);
  if (gains.lead_z < 0) gains.lead_z = ss.setpoint_delay;
  std::vector<DobPositionController> ctrl;
  std::vector<sim::WindModel> wind;
  std::vector<sim::Rng> sensor;
  std::vector<sim::RigidBodyState> x0(static_cast<std::size_t>(n));
  std::vector<sim::AttitudeSetpoint> sp0(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    ctrl.emplace_back(sc.vehicle.mass, sc.gravity, gains, sc.vehicle.max_tilt, sc.vehicle.thrust_min, sc.vehicle.thrust_max);
    ctrl.back().reset(Vec3::Zero());
    wind.emplace_back(ss, seed + 0x100000000ull * static_cast<std::uint64_t>(i + 1));
    sensor.emplace_back(seed, 100 + static_cast<std::uint64_t>(i));
    x0[iu].position = reference.vehicles[iu].position[0];
    x0[iu].attitude = reference.vehicles[iu].attitude[0].normalized();
    const Vec3 e = sim::zyx_from_quat(x0[iu].attitude);
    sp0[iu].thrust = reference.vehicles[iu].thrust[0];
    sp0[iu].roll = e.x();
    sp0[iu].pitch = e.y();
    sp0[iu].yaw = e.z();
  }
  truth.reset(reference.load_position[0], Vec3::Zero(), x0, sp0);

  const std::size_t n_obs = sc.obstacles.size() + (sc.point_map ? 1 : 0);  // the map counts as one
  const double rv = sc.vehicle.radius, rc = sc.cable.radius, rL = sc.load.radius;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double min_v = kInf, min_c = kInf, min_l = kInf, min_floor = kInf, min_sep = kInf, min_T = kInf, max_T = 0.0;
  sim::SquaredError el2, elv2;  // load position, velocity
  std::vector<sim::SquaredError> ep2(static_cast<std::size_t>(n)), ev2(static_cast<std::size_t>(n));
  std::vector<Vec3> thrust_sum(static_cast<std::size_t>(n), Vec3::Zero()), wf(static_cast<std::size_t>(n), Vec3::Zero());
  std::vector<Vec3> dhat_max(static_cast<std::size_t>(n), Vec3::Zero());
  std::vector<double> clr_t, clr_v, clr_c, clr_l;
  int thrust_count = 0;
  double collision_time = -1.0;
  std::string collision_msg;
  sim::TickSchedule sched;
  sched.per_control = per_control;
  sched.max_steps = static_cast<long long>(std::ceil((tf + st.settle_time) / h));
  // Reached: at the goal after the plan's end, held for goal_hold.
  sim::GoalHold goal;
  goal.goal = sc.goal_load;
  goal.tolerance = ss.goal_tolerance;
  goal.speed_tolerance = ss.goal_speed_tolerance;
  goal.not_before = tf;
  goal.hold = st.goal_hold;
  goal.hold_slack = 1e-9;
  sim::FlightRecord rec(static_cast<std::size_t>(n));
  // The last control tick's load state and clearances (for the checks after recording).
  Vec3 xl = Vec3::Zero();
  double cv = kInf, cc = kInf, cl = kInf, fl = kInf;
  bool finite = true;
  sim::LoopEnd end = sim::run_closed_loop(sched, goal, rec, sim::LoopHooks{
    .time = [&] { return truth.time(); },
    .replan = sim::NoHook{},
    .latch = sim::NoHook{},
    .control =
        [&](double t) {
          for (int i = 0; i < n; ++i) {
            const auto iu = static_cast<std::size_t>(i);
            const sim::RigidBodyState s = truth.vehicle(i);
            sim::Rng& rng = sensor[iu];
            const Vec3 p = s.position + rng.normal3(ss.noise_position);
            const Vec3 v = s.velocity + rng.normal3(ss.noise_velocity);
            Vec3 tv = thrust_count > 0 ? Vec3(thrust_sum[iu] / thrust_count)
                                       : Vec3(truth.actuation(i).thrust * sim::MultirotorBody::body_z(s.attitude));
            tv += rng.normal3(ss.noise_attitude).cross(tv);  // attitude estimate error
            const auto sp = ctrl[iu].update(dt_c, p, v, tv, ref.at(i, t), ref.at(i, t + gains.lead_xy),
                                            ref.at(i, t + gains.lead_z));
            truth.command(i, t, sp);
            thrust_sum[iu].setZero();
          }
          thrust_count = 0;
          // record flown and planned samples
          const std::size_t s_ref = sim::nearest_sample(ref.trajectory, ref.dt, t);
          sim::push_sample(rec.reference, ref.trajectory, s_ref, t);
          xl = truth.load_position();
          const Vec3 vl = truth.load_velocity();
          sim::push_load(rec.flown, t, xl, vl);
          const bool at_end = s_ref + 1 == ref.trajectory.size();
          el2.add(xl - ref.trajectory.load_position[s_ref]);
          elv2.add(vl - (at_end ? Vec3::Zero() : ref.trajectory.load_velocity[s_ref]));
          cv = kInf;
          cc = kInf;
          cl = kInf;
          fl = xl.z() - rL - sc.world.floor_z();
          for (const auto& ob : sc.obstacles) cl = std::min(cl, geometry::signed_distance(ob, xl) - rL);
          if (sc.point_map) cl = std::min(cl, sc.point_map->distance(xl) - rL);  // docs/maps.md
          finite = xl.allFinite();
          for (int i = 0; i < n; ++i) {
            const auto iu = static_cast<std::size_t>(i);
            const sim::RigidBodyState s = truth.vehicle(i);
            const Vec3 T = truth.cable_force(i);
            sim::push_vehicle(rec.flown, iu, s.position, s.velocity, s.attitude, truth.actuation(i).thrust, T);
            min_T = std::min(min_T, T.norm());
            max_T = std::max(max_T, T.norm());
            const auto& rv_ = ref.trajectory.vehicles[iu];
            ep2[iu].add(s.position - rv_.position[s_ref]);
            ev2[iu].add(s.velocity - (at_end ? Vec3::Zero() : rv_.velocity[s_ref]));
            dhat_max[iu] = dhat_max[iu].cwiseMax(ctrl[iu].residual_estimate().cwiseAbs());
            finite = finite && s.position.allFinite();
            fl = std::min(fl, s.position.z() - rv - sc.world.floor_z());
            for (const auto& ob : sc.obstacles) {
              cv = std::min(cv, geometry::signed_distance(ob, s.position) - rv);
              if (geometry::signed_distance(ob, xl) > (s.position - xl).norm() + rc) continue;
              cc = std::min(cc, geometry::segment_signed_distance(ob, xl, s.position, 0.25) - rc);
            }
            if (sc.point_map) {
              cv = std::min(cv, sc.point_map->distance(s.position) - rv);
              cc = std::min(cc, sc.point_map->segment_distance(xl, s.position) - rc);
            }
            for (int j = 0; j < i; ++j) min_sep = std::min(min_sep, (s.position - truth.vehicle(j).position).norm());
          }
          min_v = std::min(min_v, cv);
          min_c = std::min(min_c, cc);
          min_l = std::min(min_l, cl);
          min_floor = std::min(min_floor, fl);
          if (n_obs) {
            clr_t.push_back(t);
            clr_v.push_back(cv);
            clr_c.push_back(std::isfinite(cc) ? cc : 1e9);
            clr_l.push_back(cl);
          }
        },
    .check = [&](double t) -> std::optional<sim::LoopEnd> {
      if (!finite || (xl - sc.goal_load).norm() > 100.0)
        return sim::LoopEnd{Status::Diverged, fmt::format("state diverged at t = {:.2f} s", t)};
      if (collision_time < 0 && ((n_obs && std::min({cv, cc, cl}) < 0.0) || fl < 0.0 || min_sep < 2.0 * rv)) {
        collision_time = t;
        collision_msg = fmt::format("collision at t = {:.2f} s (vehicle {:.3f} m, cable {:.3f} m, load {:.3f} m, floor {:.3f} m, "
                                    "vehicle distance {:.3f} m)", t, cv, cc, cl, fl, min_sep);
        if (st.stop_on_collision) return sim::LoopEnd{Status::Collision, collision_msg};
      }
      return std::nullopt;
    },
    .advance =
        [&](double t) {
          for (int i = 0; i < n; ++i) {
            const auto iu = static_cast<std::size_t>(i);
            wf[iu] = wind[iu].advance(h);
            if (i == st.push_vehicle && t >= st.push_start && t < st.push_start + st.push_duration) wf[iu] += st.push_force;
          }
          truth.step(wf.data());
          for (int i = 0; i < n; ++i)
            thrust_sum[static_cast<std::size_t>(i)] +=
                truth.actuation(i).thrust * sim::MultirotorBody::body_z(truth.vehicle(i).attitude);
          ++thrust_count;
        },
  });
  Status status = end.status;
  std::string message = std::move(end.message);
  const long long slack = truth.slack_events();
  if (status == Status::NotReached)
    message = sim::not_reached_message(truth.time(), (truth.load_position() - sc.goal_load).norm());
  if (slack > 0 && (status == Status::Reached || status == Status::NotReached)) {
    status = Status::Slack;
    message = fmt::format("{} slack cable event(s); {}", slack, message);
  }
  if (collision_time >= 0 && status != Status::Collision && status != Status::Diverged) {
    status = Status::Collision;  // flown on through it (stop_on_collision = false): no contact model
    message = fmt::format("{}; flown on without a contact model: {}", collision_msg, message);
  }
  Result r;
  r.system = "team";
  r.command = "simulate";
  r.status = status;
  r.message = message;
  const double N = rec.samples();
  r.trajectory = std::move(rec.flown);
  r.reference = std::move(rec.reference);

  TeamSimMetrics& m = r.metrics.emplace<TeamSimMetrics>();
  Vec3 vmax = Vec3::Zero();
  double vnorm = 0.0;
  for (int i = 0; i < n; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    m.rmse.vehicles.push_back({i, ep2[iu].rms_axis(N), ev2[iu].rms_axis(N), dhat_max[iu]});
    vmax = vmax.cwiseMax(ep2[iu].rms_axis(N));
    vnorm = std::max(vnorm, ep2[iu].rms_of_axes(N));
  }
  // null only for what does not exist (no obstacles, +inf); a NaN stays a NaN for the writer to
  // report as numerical_error
  auto opt = [&](double v) { return n_obs && !std::isinf(v) ? std::optional<double>(v) : std::nullopt; };
  m.rmse.load = {el2.rms_axis(N), elv2.rms_axis(N)};
  m.load_rmse = el2.rms_of_axes(N);
  m.vehicle_rmse = vnorm;
  m.load_rmse_axis = el2.rms_axis(N);
  m.vehicle_rmse_axis = vmax;
  m.min_clearance = {opt(min_v), opt(min_c), opt(min_l)};
  m.min_floor_clearance = min_floor;
  m.min_inter_vehicle_distance = min_sep;
  m.slack_events = slack;
  m.taut = slack == 0;
  m.min_cable_tension = min_T;
  m.max_cable_tension = max_T;
  m.goal_reached = status == Status::Reached;
  if (collision_time >= 0) m.collision_time = collision_time;
  m.final_goal_distance = (truth.load_position() - sc.goal_load).norm();
  m.flight_time = truth.time();
  m.plan_duration = tf;
  m.seed = seed;
  m.disturbances = {ss.wind_gust_std,  ss.wind_mean,      ss.mass_mismatch,
                    ss.noise_position, ss.noise_velocity, ss.noise_attitude};
  m.cable_model = {tp.cable.stiffness, tp.cable.damping, tp.cable.rest_length};
  m.controller = {gains.kp, gains.kd, gains.observer_gain, gains.lead_xy, gains.lead_z, rate, 1.0 / dt_c};
  if (n_obs) r.extras.clearance_series = ClearanceSeries{std::move(clr_t), std::move(clr_v), std::move(clr_c), std::move(clr_l)};
  r.extras.safety_ellipsoids = sim::safety_ellipsoids(sc);
  return r;
}

const char* to_string(TeamBaseline b) {
  switch (b) {
    case TeamBaseline::None: return "none";
    case TeamBaseline::Formation: return "formation";
    case TeamBaseline::FormationStatic: return "formation_static";
  }
  return "none";
}

Result simulate_team(const Scenario& sc, std::uint64_t seed, bool baseline) {
  return simulate_team(sc, seed, baseline ? TeamBaseline::Formation : TeamBaseline::None, TeamSimSettings{});
}

Result simulate_team(const Scenario& sc, std::uint64_t seed, bool baseline, const TeamSimSettings& st) {
  return simulate_team(sc, seed, baseline ? TeamBaseline::Formation : TeamBaseline::None, st);
}

Result simulate_team(const Scenario& sc, std::uint64_t seed, TeamBaseline baseline, const TeamSimSettings& st) {
  TeamPlanResult plan = plan_team(sc);
  if (!plan.ok()) {
    Result r = std::move(plan.result);
    r.command = "simulate";
    r.message = "planning failed, nothing flown: " + r.message;
    return r;
  }
  Trajectory reference;
  std::optional<FormationBaselineSummary> baseline_info;
  if (baseline == TeamBaseline::Formation) {
    FormationBaselineResult fb = formation_baseline(sc, plan, st.formation);
    baseline_info = fb.summary();
    if (!fb.ok()) {
      Result r = std::move(plan.result);
      r.command = "simulate";
      r.status = fb.status;
      r.message = "formation baseline failed, nothing flown: " + fb.message;
      if (auto* pm = std::get_if<TeamPlanMetrics>(&r.metrics)) pm->baseline = to_string(baseline);
      r.extras.formation_baseline = baseline_info;
      return r;
    }
    reference = std::move(fb.trajectory);
  } else if (baseline == TeamBaseline::FormationStatic) {
    reference = formation_static_trajectory(sc, plan.result.trajectory);
  } else {
    reference = plan.result.trajectory;
  }
  Result r = fly_team(sc, reference, seed, st);
  if (auto* m = std::get_if<TeamSimMetrics>(&r.metrics)) m->baseline = to_string(baseline);
  r.extras.formation_baseline = baseline_info;
  const TeamPlanTiming* pt = plan.result.timing_as<TeamPlanTiming>();
  TeamSimTiming timing;
  timing.planner_ms = pt ? pt->total_ms : 0.0;
  if (baseline_info) timing.formation_baseline_ms = baseline_info->total_ms;
  r.timing = timing;
  r.extras.tension_bounds = TensionBounds{plan.bounds.tension_min, plan.bounds.tension_max};
  return r;
}

}  // namespace slung::team
