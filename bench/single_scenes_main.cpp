// Plan-to-goal rates of the single-vehicle planner on the seeded scene families
// (docs/planner.md, "Plan to the goal"):
//   slung_single_scenes [--family NAME|all] [--count N] [--first SEED] [--failures DIR]
//                       [--huber R] [--min-tension-ratio R] [--mpc-min-tension-ratio R]   (ablations)
//                       [--attitude-model first_order|time_delay] [--jump-weight W]   (planning model of
//                       every scene; planner.time_delay_jump_weight)
//   slung_single_scenes --simulate N   Monte Carlo of `slung simulate`: N seeded runs, half on the
//                                   three examples (noise seeds 1..), half on generated obstacles /
//                                   gap / free scenes (their own noise seeds); reached and no collision
//                                   counts as a success; failures listed by cause; both cores.
//   slung_single_scenes --lengths   cold complete-plan time of straight free moves of 1, 5, 10,
//                                   20, 50 m (median of 7) and of the gap example
// Every scene is planned with `slung plan`'s job (jobs::plan_single). A scene counts as a success
// when the status is `solved`, the result passes the dense check (sim::check_single, run again
// here on the written trajectory) and the trajectory ends at the goal at rest (load within
// planner.goal_tolerance and planner.goal_speed_tolerance). It also counts every `solved`
// result that is not such a success: that number must be 0. Prints a row per family and the
// cold-plan times against the move length.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "slung/core/parallel.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/scenes/single_scenes.hpp"
#include "slung/jobs/single.hpp"
#include "slung/sim/single.hpp"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Row {
  int ok = 0, total = 0, false_solved = 0;
  std::map<std::string, int> status;
  std::vector<double> ms;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace slung;
  std::string family = "all", failures;
  int count = 100;
  std::uint64_t first = 1;
  double huber = -1.0, min_tension = -1.0, mpc_min_tension = -1.0;  // < 0: the scene's (defaults)
  bool time_delay = false;  // --attitude-model time_delay
  double jump_weight = -1.0;  // --jump-weight (< 0: the default)
  bool lengths = false;
  int simulate_runs = 0;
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
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--first") first = std::stoull(next());
    else if (a == "--failures") failures = next();
    else if (a == "--lengths") lengths = true;
    else if (a == "--simulate") simulate_runs = std::stoi(next());
    else if (a == "--huber") huber = std::stod(next());
    else if (a == "--min-tension-ratio") min_tension = std::stod(next());
    else if (a == "--mpc-min-tension-ratio") mpc_min_tension = std::stod(next());
    else if (a == "--jump-weight") jump_weight = std::stod(next());
    else if (a == "--attitude-model") {
      const std::string m = next();
      if (m != "first_order" && m != "time_delay") {
        std::fprintf(stderr, "--attitude-model: first_order or time_delay, got %s\n", m.c_str());
        return 2;
      }
      time_delay = m == "time_delay";
    }
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (simulate_runs > 0) {
    const char* names[] = {"gap", "zigzag", "free"};
    const scenes::SingleFamily fams[] = {scenes::SingleFamily::Obstacles, scenes::SingleFamily::Gap,
                                         scenes::SingleFamily::Free};
    struct Run {
      std::string name, status, message;
      bool ok = false;
      int slack_events = 0;
      double slack_longest = 0.0, min_tension = 0.0;
    };
    std::vector<Run> runs(static_cast<std::size_t>(simulate_runs));
    parallel_for(simulate_runs, 0, [&](int i) {
      Scenario sc;
      std::uint64_t seed = 0;
      if (i % 2 == 0) {
        sc = io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/" + names[(i / 2) % 3] + ".yaml");
        seed = first + static_cast<std::uint64_t>(i / 6);
      } else {
        sc = scenes::generate_single_scene(fams[(i / 2) % 3], first + static_cast<std::uint64_t>(i / 6)).scenario;
        seed = first + static_cast<std::uint64_t>(i);
      }
      if (huber >= 0.0) sc.planner.huber_radius = huber;
      if (time_delay) sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
      if (jump_weight >= 0.0) sc.planner.time_delay_jump_weight = jump_weight;
      if (min_tension >= 0.0) sc.planner.min_tension_ratio = min_tension;
      if (mpc_min_tension >= 0.0) sc.controller.min_tension_ratio = mpc_min_tension;
      const Result r = jobs::simulate_single(sc, seed);
      Run& o = runs[static_cast<std::size_t>(i)];
      o.name = fmt::format("{} seed {}", sc.name, seed);
      o.status = std::string(to_string(r.status));
      o.message = r.message;
      o.ok = r.status == Status::Reached;
      if (const auto* m = r.metrics_as<SingleSimMetrics>()) {
        o.slack_events = m->slack.events;
        o.slack_longest = m->slack.longest_s;
        o.min_tension = m->min_cable_tension;
      }
    });
    int ok = 0, with_slack = 0;
    std::map<std::string, int> causes;
    for (const auto& o : runs) {
      ok += o.ok;
      with_slack += o.slack_events > 0;
      causes[o.status]++;
    }
    std::printf("simulate: %d/%d reached without collision (%.2f %%); runs with a brief slack: %d\n", ok,
                simulate_runs, 100.0 * ok / simulate_runs, with_slack);
    for (const auto& [k, v] : causes) std::printf("  %s: %d\n", k.c_str(), v);
    for (const auto& o : runs)
      if (!o.ok || o.slack_events > 0)
        std::printf("  %s: %s — %s (slack events %d, longest %.3f s, min tension %.3f N)\n", o.name.c_str(),
                    o.status.c_str(), o.message.c_str(), o.slack_events, o.slack_longest, o.min_tension);
    return 0;
  }
  if (lengths) {
    auto time_of = [](const Scenario& sc) {
      std::vector<double> ms;
      Result r;
      for (int i = 0; i < 7; ++i) {
        r = jobs::plan_single(sc);
        const auto* t = r.timing_as<SinglePlanTiming>();
        ms.push_back(t ? t->planner_ms : 0.0);
      }
      const auto* m = r.metrics_as<SinglePlanMetrics>();
      std::printf("%-12s %-16s %7.1f ms median (%s, %.2f s of flight, %d solves)\n", sc.name.c_str(),
                  to_string(r.status).data(), median(ms), m ? m->dense_check.c_str() : "-",
                  r.trajectory.t.empty() ? 0.0 : r.trajectory.t.back(), m ? m->planner.solves : 0);
    };
    for (double L : {1.0, 5.0, 10.0, 20.0, 50.0}) {
      Scenario sc = io::parse_scenario(fmt::format(
          "format: slung-scenario/1\nname: free_{:.0f}m\nsystem: single\n"
          "vehicle: {{mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {{a: -7.904, b: 7.979}}}}\n"
          "load: {{mass: 0.152, radius: 0.05}}\ncable: {{length: 1.2, radius: 0.1}}\n"
          "start: {{load_position: [0, 0, 1.3]}}\ngoal: {{load_position: [{}, 0, 1.3]}}\nobstacles: []\n",
          L, L));
      time_of(sc);
    }
    time_of(io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/gap.yaml"));
    return 0;
  }
  std::vector<scenes::SingleFamily> fams;
  if (family == "all") {
    fams.assign(std::begin(scenes::kAllSingleFamilies), std::end(scenes::kAllSingleFamilies));
  } else if (auto f = scenes::single_family_from_string(family)) {
    fams.push_back(*f);
  } else {
    std::fprintf(stderr, "unknown family %s\n", family.c_str());
    return 2;
  }
  if (!failures.empty()) std::filesystem::create_directories(failures);
  // Cold-plan time against the move length (bins of the distance).
  const double edges[] = {0.0, 2.0, 7.0, 15.0, 30.0, 1e9};
  std::map<int, std::vector<double>> by_len;
  std::vector<std::string> failed;
  for (auto fam : fams) {
    Row row;
    for (int s = 0; s < count; ++s) {
      const std::uint64_t seed = first + static_cast<std::uint64_t>(s);
      auto g = scenes::generate_single_scene(fam, seed);
      if (huber >= 0.0) g.scenario.planner.huber_radius = huber;
      if (time_delay) g.scenario.vehicle.attitude_model = AttitudeModel::TimeDelay;
      if (jump_weight >= 0.0) g.scenario.planner.time_delay_jump_weight = jump_weight;
      if (min_tension >= 0.0) g.scenario.planner.min_tension_ratio = min_tension;
      const Result r = jobs::plan_single(g.scenario);
      const auto chk = sim::check_single(g.scenario, r.trajectory);
      const Vec3 end_p = r.trajectory.load_position.back(), end_v = r.trajectory.load_velocity.back();
      const double dist = (end_p - g.scenario.goal_load).norm(), speed = end_v.norm();
      const bool at_goal =
          dist <= g.scenario.planner.goal_tolerance && speed <= g.scenario.planner.goal_speed_tolerance;
      const bool solved = r.status == Status::Solved;
      const bool ok = solved && chk.ok && at_goal;
      const auto* timing = r.timing_as<SinglePlanTiming>();
      const double ms = timing ? timing->planner_ms : 0.0;
      ++row.total;
      row.ok += ok;
      row.false_solved += solved && !ok;
      row.status[std::string(to_string(r.status))]++;
      row.ms.push_back(ms);
      int bin = 0;
      while (g.distance >= edges[bin + 1]) ++bin;
      if (ok) by_len[bin].push_back(ms);
      if (!ok) {
        failed.push_back(fmt::format("{} seed {} ({:.1f} m): {} — {} [end {:.3f} m, {:.3f} m/s; check: {}]",
                                     scenes::to_string(fam), seed, g.distance, to_string(r.status), r.message, dist,
                                     speed, chk.ok ? "passed" : chk.failure));
        if (!failures.empty()) {
          std::ofstream(std::filesystem::path(failures) / fmt::format("{}_{}.yaml", scenes::to_string(fam), seed))
              << g.yaml;
        }
      }
    }
    std::string st;
    for (const auto& [k, v] : row.status) st += fmt::format(" {}:{}", k, v);
    std::printf("%-10s %3d/%3d at goal, solved-but-not %d, median %.1f ms, max %.1f ms;%s\n",
                scenes::to_string(fam), row.ok, row.total, row.false_solved, median(row.ms),
                row.ms.empty() ? 0.0 : *std::max_element(row.ms.begin(), row.ms.end()), st.c_str());
    std::fflush(stdout);
  }
  std::printf("cold plan time against move length (successes):\n");
  for (const auto& [bin, v] : by_len)
    std::printf("  %4.0f-%-4.0f m: n %3zu, median %.1f ms, max %.1f ms\n", edges[bin],
                std::min(edges[bin + 1], 50.0), v.size(), median(v), *std::max_element(v.begin(), v.end()));
  for (const auto& f : failed) std::printf("  %s\n", f.c_str());
  return 0;
}
