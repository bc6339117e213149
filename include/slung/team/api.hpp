#pragma once
// Team jobs behind the CLI (`system: team`). Without the team module (built only when cargo is
// available for the Clarabel bridge) these throw InvalidInput naming `system`.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "slung/core/error.hpp"
#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"

namespace slung::team {

#ifdef SLUNG_HAVE_TEAM
Result plan(const Scenario& sc);
Result simulate(const Scenario& sc, std::uint64_t seed, const std::string& baseline);
nlohmann::json bench(const Scenario& sc, int repeats);
#else
inline Result plan(const Scenario&) {
  throw InvalidInput("system", "this build of slung has no team planner (it needs cargo to build Clarabel)");
}
inline Result simulate(const Scenario&, std::uint64_t, const std::string&) {
  throw InvalidInput("system", "this build of slung has no team planner (it needs cargo to build Clarabel)");
}
inline nlohmann::json bench(const Scenario&, int) {
  throw InvalidInput("system", "this build of slung has no team planner (it needs cargo to build Clarabel)");
}
#endif

}  // namespace slung::team
