// Success rates of the team planner on the seeded scene families (docs/team_benchmark.md):
//   slung_team_scenes [--family NAME|all] [--count N] [--first SEED | --seeds A,B,..] [--vehicles N] [--max-vehicles N]
//                     [--failures DIR] [--jsonl FILE]
//                     [--no-room] [--seed-bounds] [--passes N] [--pieces N] [--tension-degree N]
//                     [--no-rigid] [--no-fixed-direction] [--tension-min-share S] [--refine N] [--large-team N] [--cruise V] [--boxes] [--shared-sector]
//                     [--sector-vertices N] [--relative-pieces N] [--no-lazy] [--lazy-margin S] [--lazy-relative-margin S] [--fallback-pieces N] [--fallback-cruise F]
//                     [--sector-pieces N] [--no-free-cones] [--no-file] [--file-margin RAD] [--room-fractions a,b,..]
//                     (ablations)
//   slung_team_scenes --scenario FILE [--count N] [--extra-obstacles K] [ablations]
//                     (one scenario file planned N times: status, per-stage and total medians;
//                     K extra 0.2 m boxes, seeded, at least 1.8 m sideways from the straight
//                     start-goal line: how the time grows with the obstacle count)
// Every scene is planned with plan_team (dense checker on: a success passed it). Prints one table
// row per family and vehicle count (solved / total, median and max pipeline time) and the seeds
// that failed with their stage and message. --failures writes each failing scene's YAML there.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/scenes/team_scenes.hpp"
#include "slung/team/team_planner.hpp"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Row {
  int solved = 0, total = 0;
  std::vector<double> ms;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace slung;
  std::string family = "all", failures, jsonl, scenario_file;
  int count = 100, vehicles = 0, max_vehicles = 0;
  std::uint64_t first = 1;
  std::vector<std::uint64_t> seeds;  // --seeds: these instead of first .. first + count - 1
  int sector_vertices = 0;  // 0: the scene's (team_planner.sector_vertices)
  int extra_obstacles = 0;
  team::TeamPlanSettings settings;  // ablations: --no-room, --seed-bounds, --passes N, --pieces N
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--family") family = next();
    else if (a == "--scenario") scenario_file = next();
    else if (a == "--extra-obstacles") extra_obstacles = std::stoi(next());
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--first") first = std::stoull(next());
    else if (a == "--seeds") {  // comma-separated: exactly these seeds (instead of --first/--count)
      const std::string list = next();
      for (std::size_t p = 0; p < list.size();) {
        const std::size_t q = std::min(list.find(',', p), list.size());
        seeds.push_back(std::stoull(list.substr(p, q - p)));
        p = q + 1;
      }
    }
    else if (a == "--vehicles") vehicles = std::stoi(next());
    else if (a == "--max-vehicles") max_vehicles = std::stoi(next());  // skip larger teams (same scenes)
    else if (a == "--failures") failures = next();
    else if (a == "--jsonl") jsonl = next();
    else if (a == "--no-room") settings.team_room = false;
    else if (a == "--room-fractions" || a == "--room-levels") {  // comma-separated
      std::vector<double>& out = a == "--room-levels" ? settings.room_levels : settings.room_fractions;
      out.clear();
      const std::string v = next();
      for (std::size_t p0 = 0; p0 < v.size();) {
        const std::size_t p1 = std::min(v.find(',', p0), v.size());
        out.push_back(std::stod(v.substr(p0, p1 - p0)));
        p0 = p1 + 1;
      }
    }
    else if (a == "--seed-bounds") settings.physical_tension_bounds = false;
    else if (a == "--qp-refine") settings.load.qp.refine_max_iter = std::stoi(next());
    else if (a == "--qp-equilibrate") settings.load.qp.equilibrate = std::stoi(next()) != 0;
    else if (a == "--qp-presolve") settings.load.qp.presolve = std::stoi(next()) != 0;
    else if (a == "--qp-tol") {  // gap (relative) and feasibility tolerance of Problem 2
      settings.load.qp.tol_gap_rel = settings.load.qp.tol_feas = std::stod(next());
      settings.load.qp.tol_gap_abs = 1e-12;
    }
    else if (a == "--level-passes") settings.room_level_passes = std::stoi(next());
    else if (a == "--passes") settings.tension.sequential_passes = std::stoi(next());
    else if (a == "--sector-dbeta") settings.tension.sector_dbeta = std::stod(next());
    else if (a == "--sector-time-step") settings.tension.sector_time_step = std::stod(next());
    else if (a == "--clearance-margin") settings.tension.clearance_margin = std::stod(next());
    else if (a == "--pieces") settings.tension.first_tension_pieces = std::stoi(next());
    else if (a == "--tension-degree") settings.tension.degree = std::stoi(next()), settings.large_team_tension_degree = 0;
    else if (a == "--no-rigid") settings.tension.rigid_reference = false;
    else if (a == "--no-fixed-direction") settings.tension.fixed_direction_reference = false;
    else if (a == "--stretch") {  // comma-separated factors; "none" for no stretched references
      settings.tension.stretch_factors.clear();
      const std::string v = next();
      for (std::size_t p0 = 0; v != "none" && p0 < v.size();) {
        const std::size_t p1 = std::min(v.find(',', p0), v.size());
        settings.tension.stretch_factors.push_back(std::stod(v.substr(p0, p1 - p0)));
        p0 = p1 + 1;
      }
    }
    else if (a == "--cruise") settings.load.cruise_speed = std::stod(next());
    else if (a == "--relative-pieces") settings.tension.relative_pieces = std::stoi(next());
    else if (a == "--sector-pieces") settings.tension.sector_pieces = std::stoi(next());
    else if (a == "--tension-min-share") settings.tension_min_share = std::stod(next());
    else if (a == "--refine") settings.tension.socp.refine_max_iter = settings.load.qp.refine_max_iter = std::stoi(next());
    else if (a == "--large-team") settings.large_team = std::stoi(next());
    else if (a == "--fallback-pieces") settings.fallback_sector_pieces = std::stoi(next());
    else if (a == "--fallback-cruise") settings.fallback_cruise_factor = std::stod(next());
    else if (a == "--boxes") settings.load.polytope_corridors = false;
    else if (a == "--shared-sector") settings.tension.per_vehicle_sectors = false;
    else if (a == "--no-free-cones") settings.tension.free_cones = false;
    else if (a == "--no-file") settings.tension.file_reference = false;
    else if (a == "--file-margin") settings.tension.file_angle_margin = std::stod(next());
    else if (a == "--no-lazy") settings.tension.lazy_sector_rows = false;
    else if (a == "--lazy-margin") settings.tension.lazy_sector_margin = std::stod(next());
    else if (a == "--lazy-relative-margin") settings.tension.lazy_relative_margin = std::stod(next());
    else if (a == "--sector-vertices") sector_vertices = std::stoi(next());
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (!scenario_file.empty()) {  // one file, repeated: where the time goes
    Scenario sc = io::load_scenario(scenario_file);
    if (sector_vertices > 0) sc.team_planner.sector_vertices = sector_vertices;
    if (extra_obstacles > 0) {
      if (!sc.world.has_bounds) {
        std::fprintf(stderr, "--extra-obstacles needs world.bounds\n");
        return 2;
      }
      Random rng(12345, 0);
      const Eigen::Vector2d a = sc.start_load.head<2>(), b = sc.goal_load.head<2>();
      for (int placed = 0, tries = 0; placed < extra_obstacles && tries < 100000; ++tries) {
        Vec3 c;
        for (int ax = 0; ax < 3; ++ax) c[ax] = rng.uniform(sc.world.lower[ax] + 0.1, sc.world.upper[ax] - 0.1);
        const Eigen::Vector2d ab = b - a;
        const double u = std::clamp((c.head<2>() - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
        if ((c.head<2>() - (a + u * ab)).norm() < 1.8) continue;
        Obstacle o;
        o.shape = Obstacle::Shape::Box;
        o.name = fmt::format("extra{}", placed++);
        o.min = c - Vec3::Constant(0.1);
        o.max = c + Vec3::Constant(0.1);
        sc.obstacles.push_back(o);
      }
    }
    std::map<std::string, std::vector<double>> stage_ms;
    std::vector<double> total;
    std::string status, message;
    double room = 0.0;
    int passes = 0, lazy = 0, rows = 0, kept = 0;
    for (int r = 0; r < count; ++r) {
      const team::TeamPlanResult res = team::plan_team(sc, settings);
      const auto* timing = res.result.timing_as<TeamPlanTiming>();
      if (timing) {
        total.push_back(timing->total_ms);
        if (timing->stages_ms)
          for (const StageTime& st : *timing->stages_ms) stage_ms[st.name].push_back(st.ms);
      }
      status = to_string(res.result.status);
      message = res.result.message;
      room = res.load.team_clearance;
      passes = res.tension.socp_passes;
      lazy = res.tension.lazy_rounds;
      rows = res.tension.sector_rows;
      kept = res.tension.sector_rows_kept;
    }
    std::printf("%s: %s (%s), room %.2f m\n", scenario_file.c_str(), status.c_str(), message.c_str(), room);
    std::printf("  Problem 3: %d solves (%d lazy re-solves), sector planes %d of %d imposed in the last\n", passes,
                lazy, kept, rows);
    for (const auto& [name, v] : stage_ms) std::printf("  %-18s %8.2f ms\n", name.c_str(), median(v));
    std::printf("  %-18s %8.2f ms (median of %d)\n", "total", median(total), count);
    return 0;
  }
  std::vector<scenes::TeamFamily> fams;
  if (family == "all") {
    fams.assign(std::begin(scenes::kAllTeamFamilies), std::end(scenes::kAllTeamFamilies));
  } else {
    for (std::size_t p = 0; p != std::string::npos;) {
      const std::size_t q = family.find(',', p);
      const std::string name = family.substr(p, q == std::string::npos ? q : q - p);
      const auto f = scenes::team_family_from_string(name);
      if (!f) {
        std::fprintf(stderr, "unknown family %s\n", name.c_str());
        return 2;
      }
      fams.push_back(*f);
      p = q == std::string::npos ? q : q + 1;
    }
  }
  if (!failures.empty()) std::filesystem::create_directories(failures);
  std::ofstream log;
  if (!jsonl.empty()) log.open(jsonl);
  std::map<std::pair<std::string, int>, Row> rows;
  std::vector<std::string> failed;
  if (!seeds.empty()) count = static_cast<int>(seeds.size());
  for (auto f : fams) {
    for (int s = 0; s < count; ++s) {
      const std::uint64_t seed = seeds.empty() ? first + static_cast<std::uint64_t>(s) : seeds[static_cast<std::size_t>(s)];
      auto g = scenes::generate_team_scene(f, seed, vehicles);
      if (max_vehicles > 0 && g.vehicles > max_vehicles) continue;
      if (sector_vertices > 0) g.scenario.team_planner.sector_vertices = sector_vertices;
      const team::TeamPlanResult r = team::plan_team(g.scenario, settings);
      const auto* timing = r.result.timing_as<TeamPlanTiming>();
      const double ms = timing ? timing->total_ms : 0.0;
      auto& row = rows[{scenes::to_string(f), g.vehicles}];
      ++row.total;
      row.ms.push_back(ms);
      const bool ok = r.ok();
      row.solved += ok;
      if (!ok) {
        failed.push_back(fmt::format("{} seed {} ({} vehicles): {} [{}] {}", scenes::to_string(f), seed, g.vehicles,
                                     to_string(r.result.status), r.failed_stage, r.result.message));
        if (!failures.empty()) std::ofstream(fmt::format("{}/{}.yaml", failures, g.scenario.name)) << g.yaml;
      }
      if (log.is_open()) {
        nlohmann::json stages_ms = nlohmann::json::object();
        if (timing && timing->stages_ms)
          for (const StageTime& st : *timing->stages_ms) stages_ms[st.name] = st.ms;
        log << nlohmann::json{{"family", scenes::to_string(f)}, {"seed", seed},          {"vehicles", g.vehicles},
                              {"status", to_string(r.result.status)}, {"stage", r.failed_stage},
                              {"message", r.result.message},         {"total_ms", ms},
                              {"stages_ms", stages_ms}}
                   .dump()
            << "\n";
      }
      std::fprintf(stderr, "\r%s %d/%d", scenes::to_string(f), s + 1, count);
    }
    std::fprintf(stderr, "\n");
  }
  std::printf("| family | vehicles | solved | rate | median ms | max ms |\n|---|---|---|---|---|---|\n");
  std::map<std::string, Row> fam_total;
  for (auto& [key, row] : rows) {
    std::printf("| %s | %d | %d/%d | %.0f %% | %.0f | %.0f |\n", key.first.c_str(), key.second, row.solved, row.total,
                100.0 * row.solved / row.total, median(row.ms), *std::max_element(row.ms.begin(), row.ms.end()));
    auto& t = fam_total[key.first];
    t.solved += row.solved;
    t.total += row.total;
    t.ms.insert(t.ms.end(), row.ms.begin(), row.ms.end());
  }
  for (auto& [name, t] : fam_total)
    std::printf("| %s | all | %d/%d | %.0f %% | %.0f | %.0f |\n", name.c_str(), t.solved, t.total,
                100.0 * t.solved / t.total, median(t.ms), *std::max_element(t.ms.begin(), t.ms.end()));
  std::printf("\nfailures (%zu):\n", failed.size());
  for (const auto& s : failed) std::printf("  %s\n", s.c_str());
  return 0;
}
