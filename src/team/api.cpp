// Team jobs behind the CLI.
#include "slung/team/api.hpp"

#include <map>

#include "slung/core/deadline.hpp"
#include "slung/core/stats.hpp"
#include "slung/team/team_planner.hpp"
#include "slung/team/team_sim.hpp"

namespace slung::team {

Result plan(const Scenario& sc) { return plan_team(sc).result; }

Result simulate(const Scenario& sc, std::uint64_t seed, const std::string& baseline) {
  TeamBaseline b = TeamBaseline::None;
  if (baseline == "formation")
    b = TeamBaseline::Formation;
  else if (baseline == "formation_static")
    b = TeamBaseline::FormationStatic;
  else if (!baseline.empty())
    throw InvalidInput("--baseline", "unknown baseline '" + baseline + "' (team: 'formation' or 'formation_static')");
  return simulate_team(sc, seed, b);
}

nlohmann::json bench(const Scenario& sc, int repeats) {
  std::vector<double> total;
  std::map<std::string, std::vector<double>> stages;
  std::string status;
  for (int i = 0; i < repeats; ++i) {
    const TeamPlanResult r = plan_team(sc);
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

}  // namespace slung::team
