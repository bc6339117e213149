// Team jobs behind the CLI (slung/jobs/team.hpp).
#include "slung/jobs/team.hpp"

#include "slung/core/error.hpp"

#ifdef SLUNG_HAVE_TEAM
#include <map>
#include <vector>

#include "slung/core/deadline.hpp"
#include "slung/core/stats.hpp"
#include "slung/team/team_planner.hpp"
#include "slung/team/team_sim.hpp"
#endif

namespace slung::jobs {

#ifdef SLUNG_HAVE_TEAM

Result plan_team(const Scenario& sc) { return team::plan_team(sc).result; }

Result simulate_team(const Scenario& sc, std::uint64_t seed, const std::string& baseline) {
  team::TeamBaseline b = team::TeamBaseline::None;
  if (baseline == "formation")
    b = team::TeamBaseline::Formation;
  else if (baseline == "formation_static")
    b = team::TeamBaseline::FormationStatic;
  else if (!baseline.empty())
    throw InvalidInput("--baseline", "unknown baseline '" + baseline + "' (team: 'formation' or 'formation_static')");
  return team::simulate_team(sc, seed, b);
}

nlohmann::json bench_team(const Scenario& sc, int repeats) {
  std::vector<double> total;
  std::map<std::string, std::vector<double>> stages;
  std::string status;
  for (int i = 0; i < repeats; ++i) {
    const team::TeamPlanResult r = team::plan_team(sc);
    status = std::string(to_string(r.result.status));
    const TeamPlanTiming* timing = r.result.timing_as<TeamPlanTiming>();
    total.push_back(timing ? timing->total_ms : 0.0);
    if (timing && timing->stages_ms)
      for (const StageTime& s : *timing->stages_ms) stages[s.name].push_back(s.ms);
    if (command_deadline_passed()) break;  // --time-limit: report what was timed
  }
  nlohmann::json st = nlohmann::json::object();
  for (auto& [k, v] : stages) st[k] = summary_stats(v);
  return {{"scenario", sc.name}, {"vehicles", sc.team.count}, {"repeats", static_cast<int>(total.size())},
          {"status", status}, {"total_ms", summary_stats(total)}, {"stages_ms", st},
          {"time_limit_reached", command_deadline_passed()}};
}

#else

namespace {
[[noreturn]] void no_team() {
  throw InvalidInput("system", "this build of slung has no team planner (it needs cargo to build Clarabel)");
}
}  // namespace

Result plan_team(const Scenario&) { no_team(); }
Result simulate_team(const Scenario&, std::uint64_t, const std::string&) { no_team(); }
nlohmann::json bench_team(const Scenario&, int) { no_team(); }

#endif

}  // namespace slung::jobs
