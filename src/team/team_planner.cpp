// Team planner pipeline, see include/slung/team/team_planner.hpp.
#include "slung/team/team_planner.hpp"
#include "slung/core/timing.hpp"

#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"
#include "slung/flatness/team_flatness.hpp"
#include "slung/team/astar.hpp"
#include "slung/team/map.hpp"

namespace slung::team {
namespace {

using Clock = std::chrono::steady_clock;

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

namespace {
TeamPlanResult plan_team_stages(const Scenario& sc, const TeamPlanSettings& settings);
}  // namespace

TeamPlanResult plan_team(const Scenario& sc, const TeamPlanSettings& settings) {
  const auto t_start = Clock::now();
  try {
    return plan_team_stages(sc, settings);
  } catch (const DeadlineReached& d) {  // --time-limit inside a stage that has no partial answer
    TeamPlanResult out;
    out.result.system = "team";
    out.result.command = "plan";
    out.result.status = Status::TimeLimit;
    out.failed_stage = d.where;
    out.result.message = fmt::format("the command's time limit ({} s, --time-limit) was reached in the {} stage",
                                     command_time_limit(), d.where);
    out.result.metrics = TeamPlanMetrics{};
    out.result.timing = TeamPlanTiming{std::nullopt, ms_since(t_start)};
    return out;
  }
}

namespace {
TeamPlanResult plan_team_stages(const Scenario& sc, const TeamPlanSettings& settings) {
  const auto t_start = Clock::now();
  const int n = sc.team.count;
  if (n < 2) throw InvalidInput("vehicles.count", fmt::format("the team needs at least 2 vehicles, got {}", n));
  TeamPlanResult out;
  Result& res = out.result;
  res.system = "team";
  res.command = "plan";
  TeamPlanMetrics& metrics = res.metrics.emplace<TeamPlanMetrics>();
  std::vector<StageTime> stages;
  auto finish = [&](Status st, const std::string& stage, const std::string& msg) {
    res.status = st;
    out.failed_stage = stage;
    res.message = msg;
    if (st != Status::Solved && command_deadline_passed()) {  // --time-limit: say so first
      res.status = Status::TimeLimit;
      res.message = fmt::format("the command's time limit ({} s, --time-limit) was reached; {}", command_time_limit(), msg);
    }
    res.timing = TeamPlanTiming{stages, ms_since(t_start)};
    return out;
  };

  // ---- bounds and formation ----
  out.bounds = team_bounds(sc, settings.load.beta_min);  // throws InvalidInput
  out.formation_elevation = formation_elevation(out.bounds, sc.load.mass, sc.gravity);
  {  // the widest regular formation (cables at beta_min) must keep the planner's separation
    const double widest = 2.0 * sc.cable.length * std::cos(out.bounds.beta_min) * std::sin(M_PI / n);
    const double need = sc.team.min_separation + settings.tension.separation_margin;
    if (widest < need)
      return finish(Status::Infeasible, "formation",
                    fmt::format("formation: {} vehicles on {} m cables are at most {:.3f} m apart (regular formation "
                                "at the minimum cable elevation {:.1f} deg), less than vehicles.min_separation {} m "
                                "+ the planner's margin {} m; use fewer vehicles, a smaller separation or longer cables",
                                n, sc.cable.length, widest, out.bounds.beta_min * 180.0 / M_PI,
                                sc.team.min_separation, settings.tension.separation_margin));
  }
  const Vec3 d = sc.goal_load - sc.start_load;
  out.formation_heading = d.head<2>().norm() > 1e-9 ? std::atan2(d.y(), d.x()) : 0.0;
  // Tension range of Problem 3 and the checker (docs/team_tension.md, "Tension bounds"): the
  // seed's [T_min, T_max] assume equal vertical shares, which leaves the team almost no room to
  // change shape (+-14 % for 3 vehicles, +-10 % for 5). Physical limits instead: every cable
  // carries at least tension_min_share of its equal share (taut), and a vehicle can hold its
  // cable straight up with thrust_reserve of its thrust to spare; never narrower than the seed's.
  out.tension_min = out.bounds.tension_min;
  out.tension_max = out.bounds.tension_max;
  if (settings.physical_tension_bounds) {
    const double share = sc.load.mass * sc.gravity / n;
    out.tension_min = std::min(out.tension_min, settings.tension_min_share * share);
    if (sc.vehicle.thrust_max > 0.0)
      out.tension_max = std::max(out.tension_max, (1.0 - settings.thrust_reserve) * sc.vehicle.thrust_max -
                                                      sc.vehicle.mass * sc.gravity);
  }
  res.extras.tension_bounds = TensionBounds{out.tension_min, out.tension_max};
  res.extras.formation = FormationInfo{out.formation_elevation * 180 / M_PI, out.formation_heading * 180 / M_PI};

  // ---- map -> (room level) -> A* -> load trajectory -> tension histories ----
  // Room for the team (docs/team_load.md): the load path is planned first on the load map
  // inflated horizontally by the formation's footprint (then half of it), so that the team
  // keeps its shape where the scene allows; the first level on which both the load and the
  // tension stage solve is used, the plain load map last.
  LoadPlannerSettings ls = settings.load;
  // Room above the load for the vehicles: a cable straight up plus the vehicle's radius and the
  // sectors' clearance margin (the plain cable length let the load fly where a ceiling leaves
  // the vehicles no sector).
  if (ls.column_height < 0.0)
    ls.column_height = sc.cable.length + sc.vehicle.radius + settings.tension.clearance_margin;
  auto t0 = Clock::now();
  // The plain load map's distance field and integral wait until a level plans on it (a room
  // level that solves never does).
  OccupancyGrid base_map = load_map(sc, ls, false);
  double map_ms = ms_since(t0);
  auto base_fields = [&] {
    if (base_map.has_distance_field()) return;
    const auto tb = Clock::now();
    base_map.compute_distance_field(sc.team_planner.threads);
    base_map.compute_integral();
    map_ms += ms_since(tb);
  };
  std::vector<double> levels;
  if (!settings.room_levels.empty()) {
    for (double e : settings.room_levels) levels.push_back(std::max(0.0, e));
  } else {
    if (settings.team_room) {
      const double footprint =
          sc.cable.length * std::cos(out.formation_elevation) + sc.vehicle.radius + settings.tension.clearance_margin;
      const double extra = footprint - (sc.load.radius + ls.inflation_margin);
      if (extra > 0.0)
        for (double f : settings.room_fractions)
          if (f > 0.0) levels.push_back(f * extra);
    }
    levels.push_back(0.0);
  }

  std::optional<std::vector<float>> base_horizontal;  // the room levels' one horizontal transform
  TensionInput tin;
  tin.vehicles = n;
  tin.load_mass = sc.load.mass;
  tin.gravity = sc.gravity;
  tin.cable_length = sc.cable.length;
  tin.vehicle_radius = sc.vehicle.radius;
  tin.cable_radius = sc.cable.radius;
  tin.load_radius = sc.load.radius;
  tin.min_separation = sc.team.min_separation;
  tin.bounds = out.bounds;
  tin.bounds.tension_min = out.tension_min;
  tin.bounds.tension_max = out.tension_max;
  tin.start_tension =
      formation_tensions(n, sc.load.mass, sc.gravity, out.formation_elevation, out.formation_heading);
  tin.goal_tension = tin.start_tension;
  tin.obstacles = sc.obstacles;
  tin.map = sc.point_map;  // the map's points (sectors, candidate checks), docs/maps.md
  tin.world = sc.world;
  TensionSettings ts = settings.tension;
  if (settings.large_team_tension_degree > 0 && n >= settings.large_team) ts.degree = settings.large_team_tension_degree;
  // Measured on the six and cylinder families: Problem 3 around Algorithm 5's centres (no
  // feasible sample) solved for 0 of 8 six-vehicle scenes and 5 of 24 five-vehicle attempts,
  // the fixed-direction reference for 8 of 8 and 7 of 22 (three vehicles: 10 of 12 around the
  // centres): large teams try the reference first.
  if (n >= settings.large_team) ts.references_first = true;
  ts.samples = sc.team_planner.samples;
  ts.sector_vertices = sc.team_planner.sector_vertices;
  ts.threads = sc.team_planner.threads;
  ts.seed = sc.team_planner.seed;

  // ---- flatness: sampled states and inputs, then the dense checker ----
  struct Outcome {
    Status status = Status::Solved;
    std::string stage, message;
  };
  const Mat3 J = sc.vehicle.inertia.asDiagonal();
  const flatness::TeamFlatness fl(
      flatness::TeamFlatnessParams::uniform(n, sc.vehicle.mass, sc.load.mass, sc.cable.length, J, sc.gravity));
  double flatness_ms = 0.0, checker_ms = 0.0;
  auto sample_and_check = [&]() -> Outcome {
    auto tf0 = Clock::now();
    const double tf = out.load.trajectory.duration();
    const int steps = static_cast<int>(std::ceil(tf / settings.sample_dt - 1e-9));
    Trajectory& tr = res.trajectory;
    tr = Trajectory{};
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
        flatness_ms += ms_since(tf0);
        return {Status::NumericalError, "flatness", fmt::format("flatness: non-finite state at t = {:.2f} s", t)};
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
    flatness_ms += ms_since(tf0);
    metrics.duration_s = tf;
    metrics.max_moment_nm = max_moment;
    metrics.max_body_rate_rad_s = max_rate;

    // ---- dense checker ----
    if (settings.run_checker) {
      const auto tc0 = Clock::now();
      out.check = check_team_trajectory(sc, tr, out.tension_min, out.tension_max, settings.checker);
      checker_ms += ms_since(tc0);
      metrics.check = out.check.metrics;
      if (!out.check.ok()) {
        std::string msg = "checker:";
        for (std::size_t q = 0; q < out.check.failures.size(); ++q) msg += (q ? "; " : " ") + out.check.failures[q];
        return {out.check.status, "checker", msg};
      }
    }
    return {};
  };

  LoadStageTimings lsum;
  TensionTimings tsum;
  int room_attempts = 0;
  std::string room_messages;
  Outcome outcome;
  for (std::size_t q = 0; q < levels.size(); ++q) {
    const double e = levels[q];
    const bool last = q + 1 == levels.size();
    if (command_deadline_passed() && room_attempts > 0) break;  // --time-limit (finish says so)
    // The convex module's own checks (sizes, non-finite data: InvalidInput "convex.*") are about
    // the problem a stage built from the scenario, not about a key the user gave: the stage ends
    // as numerical_error, with the check's message.
    auto convex_failure = [](const InvalidInput& ex) { return ex.field().rfind("convex", 0) == 0; };
    auto plan_load = [&](const Scenario& s, const OccupancyGrid& m, const LoadPlannerSettings& lps) {
      LoadTrajectoryResult r;
      try {
        r = plan_load_trajectory(s, m, lps);
      } catch (const InvalidInput& ex) {
        if (!convex_failure(ex)) throw;
        r = LoadTrajectoryResult{};
        r.status = Status::NumericalError;
        r.failed_stage = LoadStage::LoadQpInfeasible;
        r.message = fmt::format("load QP (Problem 2): the problem built is not valid ({})", ex.what());
      }
      lsum.astar_ms += r.timing.astar_ms;
      lsum.sampling_ms += r.timing.sampling_ms;
      lsum.corridor_ms += r.timing.corridor_ms;
      lsum.qp_ms += r.timing.qp_ms;
      return r;
    };
    std::optional<OccupancyGrid> room;
    bool connected = true;
    if (e > 0.0) {
      t0 = Clock::now();
      if (!base_horizontal) base_horizontal = base_map.horizontal_sq_distance(sc.world.has_bounds, sc.team_planner.threads);
      room = team_room_map(sc, base_map, *base_horizontal, e, false);
      if (room->occupied(sc.start_load) || room->occupied(sc.goal_load)) {
        map_ms += ms_since(t0);
        continue;
      }
      // A level whose start does not reach its goal (A*'s own flood fill, which decides its
      // no_path) needs no distance field and no integral.
      connected = reachable(*room, room->cell_of(sc.start_load), room->cell_of(sc.goal_load));
      if (connected) {
        room->compute_distance_field(sc.team_planner.threads);
        room->compute_integral();
      }
      map_ms += ms_since(t0);
    }
    if (!room) base_fields();
    const OccupancyGrid& level_map = room ? *room : base_map;
    if (connected) {
      out.load = plan_load(sc, level_map, ls);
    } else {
      out.load = LoadTrajectoryResult{};
      out.load.status = Status::Infeasible;
      out.load.failed_stage = LoadStage::AStarNoPath;
      out.load.message = fmt::format("A* on the inflated grid: {}", to_string(AStarStatus::NoPath));
    }
    if (last && !out.load.ok() && out.load.failed_stage == LoadStage::LoadQpInfeasible &&
        sc.team_planner.segments <= 0 && settings.fallback_segment_factor > 1.0 && out.load.segments > 0 &&
        !command_deadline_passed()) {
      // more, shorter segments over the same (auto) duration
      Scenario finer = sc;
      finer.team_planner.segments =
          static_cast<int>(std::ceil(settings.fallback_segment_factor * out.load.segments - 1e-9));
      const std::string first = out.load.message;
      const int first_segments = out.load.segments;
      out.load = plan_load(finer, base_map, ls);
      if (!out.load.ok())
        out.load.message = fmt::format("{} with {} segments; with {}: {}", first, first_segments,
                                       finer.team_planner.segments, out.load.message);
    }
    out.load.team_clearance = e;
    ++room_attempts;
    if (!out.load.ok()) {
      if (last) break;
      room_messages += fmt::format("{}room {:.2f} m: load trajectory: {}", room_messages.empty() ? "" : "; ", e,
                                   out.load.message);
      continue;
    }
    tin.load = out.load.trajectory;
    tin.obstacles = near_load_path_obstacles(sc, tin.load);  // large scenes: the ones in reach (map_points.cpp)
    // Levels before the last get one tension attempt with room_level_passes sequential passes
    // (and no restarts): when the roomy path does not admit a tension history, the next level
    // is tried.
    TensionSettings tq = ts;
    if (!last) {
      tq.centre_fit = ts.centre_fit == CentreFit::Never ? CentreFit::Never : CentreFit::Always;
      tq.retry_seed_relative_sectors = false;
      tq.sequential_passes = settings.room_level_passes;
    }
    auto tensions = [&]() {
      TensionResult r;
      try {
        r = plan_tensions(tin, tq);
      } catch (const InvalidInput& ex) {
        if (!convex_failure(ex)) throw;
        r = TensionResult{};
        r.status = Status::NumericalError;
        r.failed_stage = TensionStage::Socp;
        r.message = fmt::format("tension SOCP (Problem 3): the problem built is not valid ({})", ex.what());
      }
      tsum.sampling_ms += r.timing.sampling_ms;
      tsum.sectors_ms += r.timing.sectors_ms;
      tsum.socp_ms += r.timing.socp_ms;
      return r;
    };
    out.tension = tensions();
    if (last && out.tension.failed_stage == TensionStage::Socp && settings.fallback_sector_pieces > tq.sector_pieces &&
        !command_deadline_passed()) {
      tq.sector_pieces = settings.fallback_sector_pieces;
      TensionResult again = tensions();
      if (again.ok()) {
        out.tension = std::move(again);
      } else {  // both failed: say both, keep the first (its diagnosis names the blocking sector)
        out.tension.message = fmt::format("{}; with {} sectors per segment: {}", out.tension.message, tq.sector_pieces,
                                          again.message);
      }
    }
    if (!out.tension.ok() && out.tension.failed_stage == TensionStage::Socp && sc.team_planner.segments <= 0 &&
        settings.fallback_cruise_factor > 0.0 && settings.fallback_cruise_factor < 1.0 && !command_deadline_passed()) {
      // the load slower on the same map (more segments, and each sector sees less of its motion),
      // with the level's sectors per segment (the finer ones of the try above on twice the
      // segments made failing forests take 100 s)
      LoadPlannerSettings slow = ls;
      slow.cruise_speed *= settings.fallback_cruise_factor;
      LoadTrajectoryResult slow_load = plan_load(sc, level_map, slow);
      if (slow_load.ok()) {  // tin is set anew on every level: no need to restore it
        tin.load = slow_load.trajectory;
        tin.obstacles = near_load_path_obstacles(sc, tin.load);
        tq.sector_pieces = ts.sector_pieces;
        tq.sequential_passes = ts.sequential_passes;  // also before the last level: this is its last try
        TensionResult again = tensions();
        if (again.ok()) {
          slow_load.team_clearance = e;
          out.load = std::move(slow_load);
          out.tension = std::move(again);
        } else {
          out.tension.message =
              fmt::format("{}; at {:.2g} m/s: {}", out.tension.message, slow.cruise_speed, again.message);
        }
      } else {
        out.tension.message =
            fmt::format("{}; at {:.2g} m/s: load trajectory: {}", out.tension.message, slow.cruise_speed, slow_load.message);
      }
    }
    if (out.tension.ok()) {
      // a plan the flatness map or the dense checker rejects (e.g. a vehicle tilt over the
      // limit) is not final either while another level is left
      outcome = sample_and_check();
      if (outcome.status == Status::Solved || last) break;
      room_messages += fmt::format("{}room {:.2f} m: {}", room_messages.empty() ? "" : "; ", e, outcome.message);
      continue;
    }
    room_messages += fmt::format("{}room {:.2f} m: {}", room_messages.empty() ? "" : "; ", e, out.tension.message);
  }
  if ((!out.load.ok() || !out.tension.ok()) && !res.trajectory.t.empty()) {  // an earlier level's
    res.trajectory = Trajectory{};                                               // rejected plan
    metrics.check.reset();
    metrics.duration_s.reset();
    metrics.max_moment_nm.reset();
    metrics.max_body_rate_rad_s.reset();
  }
  if (flatness_ms > 0.0) stages.push_back({"flatness", flatness_ms});
  if (checker_ms > 0.0) stages.push_back({"checker", checker_ms});
  stages.push_back({"map", map_ms});
  stages.push_back({"astar", lsum.astar_ms});
  stages.push_back({"load_sampling", lsum.sampling_ms});
  stages.push_back({"load_corridors", lsum.corridor_ms});
  stages.push_back({"load_qp", lsum.qp_ms});
  metrics.team_room_m = out.load.team_clearance;
  metrics.team_room_attempts = room_attempts;
  {
    std::vector<CorridorInfo>& cor = res.extras.corridors.emplace();
    const double T = out.load.segment_duration;
    for (std::size_t k = 0; k < out.load.corridors.size(); ++k) {
      const Corridor& c = out.load.corridors[k];
      CorridorInfo& j = cor.emplace_back();
      j.segment = k;
      j.t0 = static_cast<double>(k) * T;
      j.t1 = static_cast<double>(k + 1) * T;
      j.min = c.lower;
      j.max = c.upper;
      if (c.polytope()) {  // {x : A x <= b}: the box rows, then the half-spaces
        CorridorPolytope& p = j.polytopes.emplace_back();
        for (int a = 0; a < 3; ++a) {
          Vec3 e = Vec3::Zero();
          e(a) = 1.0;
          p.A.push_back(e);
          p.b.push_back(c.upper(a));
          p.A.push_back(-e);
          p.b.push_back(-c.lower(a));
        }
        for (std::size_t r = 0; r < c.normals.size(); ++r) {
          p.A.push_back(c.normals[r]);
          p.b.push_back(c.offsets[r]);
        }
      } else {
        j.boxes.push_back({c.lower, c.upper});
      }
    }
  }
  metrics.load_samples = out.load.samples;
  metrics.load_feasible_samples = out.load.feasible_samples;
  if (!out.load.ok())
    return finish(out.load.status, load_stage_name(out.load.failed_stage),
                  fmt::format("load trajectory: {}", out.load.message));
  metrics.load_cost = out.load.cost;

  stages.push_back({"tension_sampling", tsum.sampling_ms});
  stages.push_back({"tension_sectors", tsum.sectors_ms});
  stages.push_back({"tension_socp", tsum.socp_ms});
  metrics.tension_samples = out.tension.samples;
  metrics.tension_initialization_feasible = out.tension.initial_feasible;
  metrics.socp_passes = out.tension.socp_passes;
  {
    std::vector<SectorInfo>& secs = res.extras.sectors.emplace();
    for (int i = 0; i < n; ++i)
      for (const auto& s : out.tension.sectors) {
        SectorInfo& k = secs.emplace_back();
        k.vehicle = i;
        k.segment = s.segment;
        k.t0 = s.t0;
        k.t1 = s.t1;
        k.shared = true;
        k.free_space = s.free_space;
        for (const auto& v : s.vertices) k.vertices.push_back(sc.cable.length * v);
      }
  }
  if (!out.tension.ok()) {
    if (out.tension.diagnosis.solved) {
      const ElasticDiagnosis& d = out.tension.diagnosis;
      res.extras.elastic_diagnosis =
          ElasticDiagnosisInfo{d.family, d.segment, d.vehicle_a, d.vehicle_b, d.max_slack, d.total_slack};
    }
    return finish(out.tension.status, to_string(out.tension.failed_stage),
                  room_attempts > 1 ? room_messages : out.tension.message);
  }
  metrics.tension_cost = out.tension.cost;
  metrics.socp_iterations = out.tension.socp.iterations;
  if (outcome.status != Status::Solved)
    return finish(outcome.status, outcome.stage,
                  room_messages.empty() ? outcome.message
                                        : fmt::format("{}; room {:.2f} m: {}", room_messages,
                                                      out.load.team_clearance, outcome.message));
  return finish(Status::Solved, "", "solved");
}
}  // namespace

}  // namespace slung::team
