#pragma once
// Team jobs behind the CLI (`system: team`). Without the team module (built only when cargo is
// available for the Clarabel bridge) these throw InvalidInput naming `system`.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"

namespace slung::jobs {

/// `slung plan`: team::plan_team's result.
Result plan_team(const Scenario& sc);
/// `slung simulate`: team::simulate_team; `baseline` "" (the team plan), "formation" or
/// "formation_static" (InvalidInput naming --baseline otherwise).
Result simulate_team(const Scenario& sc, std::uint64_t seed, const std::string& baseline);
/// `slung bench`: team planner timings per stage [ms] over `repeats` plans.
nlohmann::json bench_team(const Scenario& sc, int repeats);

}  // namespace slung::jobs
