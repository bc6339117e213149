// Writer for `slung-result/1` JSON (docs/formats.md).
#include "slung/io/result_io.hpp"
#include "slung/map/point_map.hpp"
#include "slung/io/scenario_io.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include <csignal>

#if defined(_WIN32)
#include <process.h>
#define SLUNG_GETPID _getpid
#else
#include <unistd.h>
#define SLUNG_GETPID getpid
#endif

namespace slung::io {
namespace {

using nlohmann::json;

constexpr std::string_view kResultFormat = "slung-result/1";
constexpr int kSignificantDigits = 9;

// The temporary file of the write in progress, for the signal handler (one write at a time).
char g_temp_path[4096];
volatile std::sig_atomic_t g_temp_set = 0;

void remember_temp(const std::string& tmp) {
  g_temp_set = 0;
  if (tmp.size() >= sizeof g_temp_path) return;  // not remembered: too long to keep
  std::memcpy(g_temp_path, tmp.c_str(), tmp.size() + 1);
  g_temp_set = 1;
}

void forget_temp() { g_temp_set = 0; }

void (*g_write_hook)() = nullptr;

extern "C" void on_fatal_signal(int sig) {
  if (g_temp_set) {
#if defined(_WIN32)
    std::remove(g_temp_path);
#else
    ::unlink(g_temp_path);  // async-signal-safe
#endif
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

/// Rounds to kSignificantDigits significant digits (the JSON dump then prints the shortest
/// representation of the rounded double, so files stay small). Finite values only.
double round_number(double x) {
  if (x == 0.0) return 0.0;
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific, kSignificantDigits - 1);
  double r = x;
  std::from_chars(buf, res.ptr, r);
  return r;
}

/// Applies round_number to every floating-point value of a JSON tree, in place, and collects the
/// JSON paths of non-finite values (left in place for the caller to remove; `null` is only ever
/// written on purpose, for values that do not exist: docs/formats.md).
void round_tree(json& j, std::string& path, std::vector<std::string>& non_finite) {
  if (j.is_number_float()) {
    const double x = j.get<double>();
    if (std::isfinite(x)) {
      j = round_number(x);
    } else if (non_finite.size() < 1000) {
      non_finite.push_back(path.empty() ? "(root)" : path);
    }
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::size_t n = path.size();
      if (n) path += '.';
      path += it.key();
      round_tree(it.value(), path, non_finite);
      path.resize(n);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::size_t n = path.size();
      path += '[';
      path += std::to_string(i);
      path += ']';
      round_tree(j[i], path, non_finite);
      path.resize(n);
    }
  }
}

void round_tree(json& j) {
  std::string path;
  std::vector<std::string> non_finite;
  round_tree(j, path, non_finite);
  if (!non_finite.empty())
    throw std::domain_error(fmt::format("non-finite value at {} ({} in all)", non_finite.front(), non_finite.size()));
}

/// Removes every non-finite number of a tree: object members are erased, arrays that hold one
/// are emptied (a trajectory array with a hole would no longer line up with `t`).
bool strip_non_finite(json& j) {
  if (j.is_number_float()) return !std::isfinite(j.get<double>());
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (strip_non_finite(it.value())) it = j.erase(it);
      else ++it;
    }
  } else if (j.is_array()) {
    bool bad = false;
    for (auto& e : j) bad = strip_non_finite(e) || bad;
    if (bad) return true;
  }
  return false;
}

json vec3_list(const std::vector<Vec3>& v) {
  json a = json::array();
  for (const Vec3& p : v) a.push_back(json::array({p.x(), p.y(), p.z()}));
  return a;
}

json quat_list(const std::vector<Quat>& v) {
  json a = json::array();
  for (const Quat& q : v) a.push_back(json::array({q.w(), q.x(), q.y(), q.z()}));
  return a;
}

json double_list(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(x);
  return a;
}

/// Every per-sample array is either empty (not recorded) or as long as `t`.
void check_length(std::size_t n, std::size_t expected, const std::string& what) {
  if (n != 0 && n != expected) {
    throw std::logic_error(fmt::format("trajectory {}: {} samples, but t has {}", what, n, expected));
  }
}

json trajectory_json(const Trajectory& tr) {
  const std::size_t n = tr.t.size();
  check_length(tr.load_position.size(), n, "load.position");
  check_length(tr.load_velocity.size(), n, "load.velocity");
  json j;
  j["t"] = double_list(tr.t);
  j["load"] = {{"position", vec3_list(tr.load_position)}, {"velocity", vec3_list(tr.load_velocity)}};
  json vehicles = json::array();
  for (std::size_t i = 0; i < tr.vehicles.size(); ++i) {
    const VehicleTrack& v = tr.vehicles[i];
    const std::string name = fmt::format("vehicles[{}]", i);
    check_length(v.position.size(), n, name + ".position");
    check_length(v.velocity.size(), n, name + ".velocity");
    check_length(v.attitude.size(), n, name + ".attitude_wxyz");
    check_length(v.thrust.size(), n, name + ".thrust");
    vehicles.push_back({{"position", vec3_list(v.position)},
                        {"velocity", vec3_list(v.velocity)},
                        {"attitude_wxyz", quat_list(v.attitude)},
                        {"thrust", double_list(v.thrust)}});
  }
  j["vehicles"] = std::move(vehicles);
  json cables = json::array();
  for (std::size_t i = 0; i < tr.cables.size(); ++i) {
    check_length(tr.cables[i].tension.size(), n, fmt::format("cables[{}].tension", i));
    cables.push_back({{"tension", vec3_list(tr.cables[i].tension)}});
  }
  j["cables"] = std::move(cables);
  return j;
}

// ---- metrics, timing and extras (slung/core/metrics.hpp): the keys of docs/formats.md ----

json vec3(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json vec3_array(const std::vector<Vec3>& v) {
  json a = json::array();
  for (const Vec3& p : v) a.push_back(vec3(p));
  return a;
}

/// A value that may not exist: `null` (docs/formats.md lists where).
json or_null(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

/// Sets j[key] when the value is present.
template <class T>
void put(json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = *v;
}

json to_json(const std::optional<SummaryStats>& s) {
  if (!s) return json::object();
  return {{"median", s->median}, {"mean", s->mean}, {"min", s->min}, {"max", s->max}, {"count", s->count}};
}

json to_json(const BodyClearances& c) {
  return {{"vehicle", or_null(c.vehicle)}, {"cable", or_null(c.cable)}, {"load", or_null(c.load)}};
}

json to_json(const SingleClearances& c) {
  json j = to_json(static_cast<const BodyClearances&>(c));
  json per = json::array();
  for (const ObstacleClearance& o : c.per_obstacle)
    per.push_back({{"obstacle", o.obstacle}, {"name", o.name}, {"vehicle", o.vehicle}, {"cable", o.cable},
                   {"load", o.load}});
  j["per_obstacle"] = std::move(per);
  return j;
}

json to_json(const CableModelMetrics& c) {
  return {{"stiffness_n_m", c.stiffness_n_m}, {"damping_n_s_m", c.damping_n_s_m}, {"rest_length_m", c.rest_length_m}};
}

json to_json(const SinglePlanMetrics& m) {
  return {{"min_clearance", to_json(m.min_clearance)},
          {"min_floor_clearance", m.min_floor_clearance},
          {"min_cable_tension", m.min_cable_tension},
          {"max_tilt_deg", m.max_tilt_deg},
          {"max_cable_angle_deg", m.max_cable_angle_deg},
          {"thrust_range", json::array({m.thrust_range[0], m.thrust_range[1]})},
          {"dense_check", m.dense_check},
          {"planner",
           {{"outer_iterations", m.planner.outer_iterations},
            {"iterations", m.planner.iterations},
            {"cost", m.planner.cost},
            {"max_violation", m.planner.max_violation},
            {"solves", m.planner.solves},
            {"horizon_s", m.planner.horizon_s},
            {"minkowski", m.planner.minkowski}}},
          {"final_goal_distance", m.final_goal_distance},
          {"final_speed", m.final_speed}};
}

json to_json(const SingleSimMetrics& m) {
  return {{"load_rmse", m.load_rmse},
          {"vehicle_rmse", m.vehicle_rmse},
          {"load_rmse_axis", vec3(m.load_rmse_axis)},
          {"vehicle_rmse_axis", vec3(m.vehicle_rmse_axis)},
          {"min_clearance", to_json(m.min_clearance)},
          {"min_floor_clearance", m.min_floor_clearance},
          {"min_cable_tension", m.min_cable_tension},
          {"taut", m.taut},
          {"slack", {{"events", m.slack.events}, {"duration_s", m.slack.duration_s}, {"longest_s", m.slack.longest_s}}},
          {"cable_model", to_json(m.cable_model)},
          {"max_cable_angle_deg", m.max_cable_angle_deg},
          {"goal_reached", m.goal_reached},
          {"final_goal_distance", m.final_goal_distance},
          {"flight_time", m.flight_time},
          {"replans", m.replans},
          {"planner_status_counts", m.planner_status_counts},
          {"mpc_status_counts", m.mpc_status_counts},
          {"mpc_tension_floor_steps", m.mpc_tension_floor_steps},
          {"seed", m.seed}};
}

json to_json(const TeamCheckMetrics& m) {
  return {{"samples", m.samples},
          {"max_step_s", m.max_step_s},
          {"max_cable_length_error_m", m.max_cable_length_error_m},
          {"max_tension_direction_error_rad", m.max_tension_direction_error_rad},
          {"min_tension_n", m.min_tension_n},
          {"max_tension_n", m.max_tension_n},
          {"tension_min_bound_n", m.tension_min_bound_n},
          {"tension_max_bound_n", m.tension_max_bound_n},
          {"min_separation_m", or_null(m.min_separation_m)},
          {"min_clearance_vehicle_m", or_null(m.min_clearance_vehicle_m)},
          {"min_clearance_cable_m", or_null(m.min_clearance_cable_m)},
          {"min_clearance_load_m", or_null(m.min_clearance_load_m)},
          {"min_floor_clearance_m", m.min_floor_clearance_m},
          {"min_world_bounds_margin_m", or_null(m.min_world_bounds_margin_m)},
          {"min_thrust_n", m.min_thrust_n},
          {"max_thrust_n", m.max_thrust_n},
          {"max_tilt_deg", m.max_tilt_deg},
          {"passed", m.passed}};
}

json to_json(const TeamPlanMetrics& m) {
  json j = json::object();
  put(j, "duration_s", m.duration_s);
  put(j, "max_moment_nm", m.max_moment_nm);
  put(j, "max_body_rate_rad_s", m.max_body_rate_rad_s);
  if (m.check) j["check"] = to_json(*m.check);
  put(j, "team_room_m", m.team_room_m);
  put(j, "team_room_attempts", m.team_room_attempts);
  put(j, "load_samples", m.load_samples);
  put(j, "load_feasible_samples", m.load_feasible_samples);
  put(j, "load_cost", m.load_cost);
  put(j, "tension_samples", m.tension_samples);
  put(j, "tension_initialization_feasible", m.tension_initialization_feasible);
  put(j, "socp_passes", m.socp_passes);
  put(j, "tension_cost", m.tension_cost);
  put(j, "socp_iterations", m.socp_iterations);
  put(j, "baseline", m.baseline);
  return j;
}

json to_json(const RmsErrors& e) { return {{"position", vec3(e.position)}, {"velocity", vec3(e.velocity)}}; }

json to_json(const TeamSimMetrics& m) {
  json veh = json::array();
  for (const VehicleRms& v : m.rmse.vehicles)
    veh.push_back({{"vehicle", v.vehicle}, {"position", vec3(v.position)}, {"velocity", vec3(v.velocity)},
                   {"max_abs_observer_estimate_n", vec3(v.max_abs_observer_estimate_n)}});
  const DisturbanceMetrics& d = m.disturbances;
  const TeamControllerMetrics& c = m.controller;
  json j = {{"rmse", {{"load", to_json(m.rmse.load)}, {"vehicles", std::move(veh)}}},
            {"load_rmse", m.load_rmse},
            {"vehicle_rmse", m.vehicle_rmse},
            {"load_rmse_axis", vec3(m.load_rmse_axis)},
            {"vehicle_rmse_axis", vec3(m.vehicle_rmse_axis)},
            {"min_clearance", to_json(m.min_clearance)},
            {"min_floor_clearance", m.min_floor_clearance},
            {"min_inter_vehicle_distance", m.min_inter_vehicle_distance},
            {"slack_events", m.slack_events},
            {"taut", m.taut},
            {"min_cable_tension", m.min_cable_tension},
            {"max_cable_tension", m.max_cable_tension},
            {"goal_reached", m.goal_reached},
            {"collision_time", or_null(m.collision_time)},
            {"final_goal_distance", m.final_goal_distance},
            {"flight_time", m.flight_time},
            {"plan_duration", m.plan_duration},
            {"seed", m.seed},
            {"disturbances",
             {{"wind_gust_std_n", d.wind_gust_std_n}, {"wind_mean_n", d.wind_mean_n}, {"mass_mismatch", d.mass_mismatch},
              {"noise_position_m", d.noise_position_m}, {"noise_velocity_m_s", d.noise_velocity_m_s},
              {"noise_attitude_rad", d.noise_attitude_rad}}},
            {"cable_model", to_json(m.cable_model)},
            {"controller",
             {{"kp", vec3(c.kp)}, {"kd", vec3(c.kd)}, {"observer_gain", c.observer_gain}, {"lead_xy_s", c.lead_xy_s},
              {"lead_z_s", c.lead_z_s}, {"truth_rate_hz", c.truth_rate_hz}, {"control_rate_hz", c.control_rate_hz}}}};
  put(j, "baseline", m.baseline);
  return j;
}

json to_json(const SinglePlanTiming& t) { return {{"planner_ms", t.planner_ms}}; }
json to_json(const SingleSimTiming& t) { return {{"planner_ms", to_json(t.planner_ms)}, {"mpc_ms", to_json(t.mpc_ms)}}; }
json to_json(const TeamPlanTiming& t) {
  json j = {{"total_ms", t.total_ms}};
  if (t.stages_ms) {
    json st = json::object();
    for (const StageTime& s : *t.stages_ms) st[s.name] = s.ms;
    j["stages_ms"] = std::move(st);
  }
  return j;
}
json to_json(const TeamSimTiming& t) {
  json j = {{"planner_ms", t.planner_ms}};
  put(j, "formation_baseline_ms", t.formation_baseline_ms);
  return j;
}

/// The object of a metrics or timing variant ({} for std::monostate).
template <class Variant>
json variant_json(const Variant& v) {
  return std::visit(
      [](const auto& x) -> json {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::monostate>) return json::object();
        else return to_json(x);
      },
      v);
}

json time_series(const TimeSeries& s) { return {{"t", s.t}, {"ms", s.ms}}; }

void add_extras(json& j, const ResultExtras& e) {
  if (e.safety_ellipsoids) {
    const SafetyEllipsoids& s = *e.safety_ellipsoids;
    j["safety_ellipsoids"] = {{"vehicle", {{"radius", s.vehicle_radius}, {"half_height", s.vehicle_half_height}}},
                              {"cable", {{"radius", s.cable_radius}}},
                              {"load", {{"radius", s.load_radius}}}};
  }
  if (e.tension_bounds) j["tension_bounds"] = {{"min", e.tension_bounds->min}, {"max", or_null(e.tension_bounds->max)}};
  if (e.timing_series)
    j["timing_series"] = {{"planner", time_series(e.timing_series->planner)}, {"mpc", time_series(e.timing_series->mpc)}};
  if (e.clearance_series) {
    const ClearanceSeries& c = *e.clearance_series;
    j["clearance_series"] = {{"t", c.t}, {"vehicle", c.vehicle}, {"cable", c.cable}, {"load", c.load}};
  }
  if (e.formation)
    j["formation"] = {{"elevation_deg", e.formation->elevation_deg}, {"heading_deg", e.formation->heading_deg}};
  if (e.corridors) {
    json cor = json::array();
    for (const CorridorInfo& c : *e.corridors) {
      json k = {{"segment", c.segment}, {"t0", c.t0}, {"t1", c.t1}, {"min", vec3(c.min)}, {"max", vec3(c.max)}};
      if (!c.polytopes.empty()) {
        json ps = json::array();
        for (const CorridorPolytope& p : c.polytopes) ps.push_back({{"A", vec3_array(p.A)}, {"b", p.b}});
        k["polytopes"] = std::move(ps);
      }
      if (!c.boxes.empty()) {
        json bs = json::array();
        for (const CorridorBox& b : c.boxes) bs.push_back({{"min", vec3(b.min)}, {"max", vec3(b.max)}});
        k["boxes"] = std::move(bs);
      }
      cor.push_back(std::move(k));
    }
    j["corridors"] = std::move(cor);
  }
  if (e.sectors) {
    json secs = json::array();
    for (const SectorInfo& s : *e.sectors)
      secs.push_back({{"vehicle", s.vehicle}, {"segment", s.segment}, {"t0", s.t0}, {"t1", s.t1}, {"shared", s.shared},
                      {"free_space", s.free_space}, {"vertices", vec3_array(s.vertices)}});
    j["sectors"] = std::move(secs);
  }
  if (e.elastic_diagnosis) {
    const ElasticDiagnosisInfo& d = *e.elastic_diagnosis;
    j["elastic_diagnosis"] = {{"family", d.family},           {"segment", d.segment},
                              {"vehicle_a", d.vehicle_a},     {"vehicle_b", d.vehicle_b},
                              {"max_slack_n", d.max_slack_n}, {"total_slack_n", d.total_slack_n}};
  }
  if (e.formation_baseline) {
    const FormationBaselineSummary& f = *e.formation_baseline;
    j["formation_baseline"] = {{"method", f.method},
                               {"status", std::string(to_string(f.status))},
                               {"message", f.message},
                               {"max_offset_m", f.max_offset_m},
                               {"separation_m", f.separation_m},
                               {"obstacle_planes", f.obstacle_planes},
                               {"cable_planes", f.cable_planes},
                               {"nominal_plane_violations", f.nominal_plane_violations},
                               {"min_nominal_plane_margin_m", f.min_nominal_plane_margin_m},
                               {"min_nominal_separation_m", f.min_nominal_separation_m},
                               {"cost", f.cost},
                               {"cost_order", f.cost_order},
                               {"max_load_force_residual_n", f.max_load_force_residual_n},
                               {"rms_load_force_residual_n", f.rms_load_force_residual_n},
                               {"qp_iterations", f.qp_iterations},
                               {"qp_ms", f.qp_ms},
                               {"build_ms", f.build_ms},
                               {"total_ms", f.total_ms}};
  }
}

}  // namespace

json trajectory_to_json(const Trajectory& tr) {
  json j = trajectory_json(tr);
  round_tree(j);
  return j;
}

json result_to_json(const Result& r) {
  json j;
  j["format"] = kResultFormat;
  j["system"] = r.system;
  j["command"] = r.command;
  j["status"] = std::string(to_string(r.status));
  j["message"] = r.message;
  j["timing"] = variant_json(r.timing);
  j["metrics"] = variant_json(r.metrics);
  j["scenario"] = r.scenario ? scenario_to_json(*r.scenario) : json::object();
  j["trajectory"] = trajectory_json(r.trajectory);
  if (r.reference) j["reference"] = trajectory_json(*r.reference);
  add_extras(j, r.extras);  // typed: their keys cannot collide with the standard ones
  if (r.scenario && r.scenario->point_map) {
    // The scenario's map for viewers (docs/maps.md): its file, kind, ball radius and at most
    // map.view_points of its points (decimated).
    const map::PointMap& m = *r.scenario->point_map;
    json pts = json::array();
    for (const Vec3& p : m.decimated(static_cast<std::size_t>(r.scenario->map.view_points))) pts.push_back({p.x(), p.y(), p.z()});
    j["map"] = {{"source", m.source()}, {"kind", m.kind()}, {"radius", m.radius()}, {"total_points", m.size()},
                {"points", std::move(pts)}};
  }
  std::string path;
  std::vector<std::string> non_finite;
  round_tree(j, path, non_finite);
  if (!non_finite.empty()) {
    // The backstop behind the stages' own checks: a result never carries NaN or Inf (nor a null
    // in their place). The values are removed (a trajectory with one is emptied), the status
    // becomes numerical_error and the message names where they were.
    std::string where;
    for (std::size_t i = 0; i < non_finite.size() && i < 5; ++i) where += (i ? ", " : "") + non_finite[i];
    if (non_finite.size() > 5) where += fmt::format(" and {} more", non_finite.size() - 5);
    for (const std::string tr : {"trajectory", "reference"}) {
      for (const std::string& p : non_finite) {
        if (p.compare(0, tr.size(), tr) == 0 && (p.size() == tr.size() || p[tr.size()] == '.')) {
          j[tr] = trajectory_json(Trajectory{});
          break;
        }
      }
    }
    strip_non_finite(j);
    j["status"] = std::string(to_string(Status::NumericalError));
    j["message"] = fmt::format("{}: non-finite value(s) at {} (removed); the {} had reported {}: {}", r.command, where,
                               r.command, to_string(r.status), r.message);
  }
  return j;
}

namespace detail {
void set_write_hook_for_tests(void (*hook)()) { g_write_hook = hook; }
}  // namespace detail

void install_temp_file_cleanup() {
  std::signal(SIGINT, on_fatal_signal);
  std::signal(SIGTERM, on_fatal_signal);
#if !defined(_WIN32)
  std::signal(SIGHUP, on_fatal_signal);
#endif
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  if (path == "-") {  // standard output
    const bool ok = (contents.empty() || std::fwrite(contents.data(), 1, contents.size(), stdout) == contents.size()) &&
                    std::fflush(stdout) == 0;
    if (!ok) throw std::runtime_error(fmt::format("cannot write to standard output: {}", std::strerror(errno)));
    return;
  }
  // An existing file that is not a regular one (/dev/stdout, a pipe): written in place, there is
  // nothing to replace atomically.
  {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) &&
        !std::filesystem::is_directory(st)) {
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
      const bool ok = (contents.empty() || std::fwrite(contents.data(), 1, contents.size(), f) == contents.size()) &&
                      std::fflush(f) == 0;
      const int err = errno;
      if (std::fclose(f) != 0 || !ok) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
      return;
    }
  }
  const std::string tmp = fmt::format("{}.tmp.{}", path, static_cast<long>(SLUNG_GETPID()));
  remember_temp(tmp);  // before it exists: a signal between fopen and the store would leave it
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    forget_temp();
    throw std::runtime_error(fmt::format("cannot write '{}': cannot create temporary file '{}': {}", path, tmp,
                                         std::strerror(errno)));
  }
  const std::size_t written = contents.empty() ? 0 : std::fwrite(contents.data(), 1, contents.size(), f);
  bool ok = written == contents.size();
  int err = ok ? 0 : errno;
  if (ok && std::fflush(f) != 0) {
    ok = false;
    err = errno;
  }
#if !defined(_WIN32)
  if (ok && ::fsync(fileno(f)) != 0 && errno != EINVAL && errno != EROFS) {  // EINVAL: e.g. pipes, /dev/null
    ok = false;
    err = errno;
  }
#endif
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (ok && g_write_hook) g_write_hook();
  if (ok && std::rename(tmp.c_str(), path.c_str()) != 0) {
    ok = false;
    err = errno;
  }
  if (!ok) std::remove(tmp.c_str());
  forget_temp();
  if (!ok) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
}

void write_result(const std::string& path, const Result& r) { write_file_atomic(path, result_to_json(r).dump() + "\n"); }

}  // namespace slung::io
