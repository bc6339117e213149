// Team planner pipeline, see include/slung/team/team_planner.hpp.
#include "slung/team/team_planner.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/flatness/team_flatness.hpp"

namespace slung::team {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

const char* load_stage_name(LoadStage s) {
  switch (s) {
    case LoadStage::AStarNoPath: return "astar";
    case LoadStage::SamplingInfeasible: return "load_sampling";
    case LoadStage::LoadQpInfeasible: return "load_qp";
    case LoadStage::None: break;
  }
  return "load";
}

}  // namespace

TeamPlanResult plan_team(const Scenario& sc) { return plan_team(sc, TeamPlanSettings{}); }

TeamPlanResult plan_team(const Scenario& sc, const TeamPlanSettings& settings) {
  const auto t_start = Clock::now();
  const int n = sc.team.count;
  if (n < 2) throw InvalidInput("vehicles.count", fmt::format("the team needs at least 2 vehicles, got {}", n));
  TeamPlanResult out;
  Result& res = out.result;
  res.system = "team";
  res.command = "plan";
  nlohmann::json stages = nlohmann::json::object();
  auto finish = [&](Status st, const std::string& stage, const std::string& msg) {
    res.status = st;
    out.failed_stage = stage;
    res.message = msg;
    res.timing["stages_ms"] = stages;
    res.timing["total_ms"] = ms_since(t_start);
    return out;
  };

  // ---- bounds and formation ----
  out.bounds = team_bounds(sc, settings.load.beta_min);  // throws InvalidInput
  out.formation_elevation = formation_elevation(out.bounds, sc.load.mass, sc.gravity);
  const Vec3 d = sc.goal_load - sc.start_load;
  out.formation_heading = d.head<2>().norm() > 1e-9 ? std::atan2(d.y(), d.x()) : 0.0;
  res.extras["tension_bounds"] = {{"min", out.bounds.tension_min}, {"max", out.bounds.tension_max}};
  res.extras["formation"] = {{"elevation_deg", out.formation_elevation * 180 / M_PI},
                             {"heading_deg", out.formation_heading * 180 / M_PI}};

  // ---- map -> A* -> load trajectory (team-A) ----
  out.load = plan_load_trajectory(sc, settings.load);
  const auto& lt = out.load.timing;
  stages["map"] = lt.map_ms;
  stages["astar"] = lt.astar_ms;
  stages["load_sampling"] = lt.sampling_ms;
  stages["load_corridors"] = lt.corridor_ms;
  stages["load_qp"] = lt.qp_ms;
  {
    nlohmann::json cor = nlohmann::json::array();
    const double T = sc.team_planner.segment_duration;
    for (std::size_t k = 0; k < out.load.corridors.size(); ++k)
      cor.push_back({{"segment", k},
                     {"t0", k * T},
                     {"t1", (k + 1) * T},
                     {"min", vec_json(out.load.corridors[k].lower)},
                     {"max", vec_json(out.load.corridors[k].upper)}});
    res.extras["corridors"] = cor;
  }
  res.metrics["load_samples"] = out.load.samples;
  res.metrics["load_feasible_samples"] = out.load.feasible_samples;
  if (!out.load.ok())
    return finish(out.load.status, load_stage_name(out.load.failed_stage),
                  fmt::format("load trajectory: {}", out.load.message));
  res.metrics["load_cost"] = out.load.cost;

  // ---- tension histories ----
  TensionInput tin;
  tin.load = out.load.trajectory;
  tin.vehicles = n;
  tin.load_mass = sc.load.mass;
  tin.gravity = sc.gravity;
  tin.cable_length = sc.cable.length;
  tin.vehicle_radius = sc.vehicle.radius;
  tin.cable_radius = sc.cable.radius;
  tin.load_radius = sc.load.radius;
  tin.min_separation = sc.team.min_separation;
  tin.bounds = out.bounds;
  tin.start_tension =
      formation_tensions(n, sc.load.mass, sc.gravity, out.formation_elevation, out.formation_heading);
  tin.goal_tension = tin.start_tension;
  tin.obstacles = sc.obstacles;
  tin.world = sc.world;
  TensionSettings ts = settings.tension;
  ts.samples = sc.team_planner.samples;
  ts.sector_vertices = sc.team_planner.sector_vertices;
  ts.threads = sc.team_planner.threads;
  ts.seed = sc.team_planner.seed;
  out.tension = plan_tensions(tin, ts);
  stages["tension_sampling"] = out.tension.timing.sampling_ms;
  stages["tension_sectors"] = out.tension.timing.sectors_ms;
  stages["tension_socp"] = out.tension.timing.socp_ms;
  res.metrics["tension_samples"] = out.tension.samples;
  res.metrics["tension_initialization_feasible"] = out.tension.initial_feasible;
  {
    nlohmann::json secs = nlohmann::json::array();
    for (int i = 0; i < n; ++i)
      for (const auto& s : out.tension.sectors) {
        nlohmann::json verts = nlohmann::json::array();
        for (const auto& v : s.vertices) verts.push_back(vec_json(sc.cable.length * v));
        secs.push_back({{"vehicle", i}, {"segment", s.segment}, {"t0", s.t0}, {"t1", s.t1}, {"shared", true},
                        {"free_space", s.free_space}, {"vertices", verts}});
      }
    res.extras["sectors"] = secs;
  }
  if (!out.tension.ok())
    return finish(out.tension.status, to_string(out.tension.failed_stage), out.tension.message);
  res.metrics["tension_cost"] = out.tension.cost;
  res.metrics["socp_iterations"] = out.tension.socp.iterations;

  // ---- flatness: sampled states and inputs ----
  auto t0 = Clock::now();
  const Mat3 J = sc.vehicle.inertia.asDiagonal();
  const flatness::TeamFlatness fl(
      flatness::TeamFlatnessParams::uniform(n, sc.vehicle.mass, sc.load.mass, sc.cable.length, J, sc.gravity));
  const double tf = out.load.trajectory.duration();
  const int steps = static_cast<int>(std::ceil(tf / settings.sample_dt - 1e-9));
  Trajectory& tr = res.trajectory;
  tr.vehicles.resize(n);
  tr.cables.resize(n);
  flatness::FlatOutputs z;
  z.tension.resize(n - 1);
  flatness::TeamFlatState fs;
  double max_moment = 0.0, max_rate = 0.0;
  // derivative curves once (evaluate3(t, k) would rebuild them at every call)
  std::vector<bernstein::PiecewiseBernstein> dload, dten;
  for (int k = 0; k < flatness::kLoadDerivatives; ++k) dload.push_back(out.load.trajectory.derivative(k));
  for (int i = 1; i < n; ++i)
    for (int k = 0; k < flatness::kTensionDerivatives; ++k) dten.push_back(out.tension.tensions[i].derivative(k));
  for (int s = 0; s <= steps; ++s) {
    const double t = std::min(tf, s * settings.sample_dt);
    for (int k = 0; k < flatness::kLoadDerivatives; ++k) z.load[k] = dload[k].evaluate3(t);
    for (int i = 1; i < n; ++i)
      for (int k = 0; k < flatness::kTensionDerivatives; ++k)
        z.tension[i - 1][k] = dten[(i - 1) * flatness::kTensionDerivatives + k].evaluate3(t);
    fl.evaluate(z, fs);
    if (!flatness::all_finite(fs)) {
      stages["flatness"] = ms_since(t0);
      return finish(Status::NumericalError, "flatness", fmt::format("flatness: non-finite state at t = {:.2f} s", t));
    }
    tr.t.push_back(t);
    tr.load_position.push_back(fs.load[0]);
    tr.load_velocity.push_back(fs.load[1]);
    for (int i = 0; i < n; ++i) {
      const auto& v = fs.vehicles[i];
      tr.vehicles[i].position.push_back(v.position[0]);
      tr.vehicles[i].velocity.push_back(v.position[1]);
      tr.vehicles[i].attitude.push_back(v.attitude);
      tr.vehicles[i].thrust.push_back(v.thrust);
      tr.cables[i].tension.push_back(v.tension[0]);
      max_moment = std::max(max_moment, v.moment.norm());
      max_rate = std::max(max_rate, v.omega.norm());
    }
  }
  stages["flatness"] = ms_since(t0);
  res.metrics["duration_s"] = tf;
  res.metrics["max_moment_nm"] = max_moment;
  res.metrics["max_body_rate_rad_s"] = max_rate;

  // ---- dense checker ----
  if (settings.run_checker) {
    t0 = Clock::now();
    out.check = check_team_trajectory(sc, tr, out.bounds.tension_min, out.bounds.tension_max, settings.checker);
    stages["checker"] = ms_since(t0);
    res.metrics["check"] = out.check.metrics;
    if (!out.check.ok()) {
      std::string msg = "checker:";
      for (const auto& f : out.check.failures) msg += " " + f + ";";
      return finish(out.check.status, "checker", msg);
    }
  }
  return finish(Status::Solved, "", "solved");
}

}  // namespace slung::team
