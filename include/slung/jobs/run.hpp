#pragma once
// What `slung plan FILE`, `slung simulate FILE` and `slung bench FILE` run, for the CLI and the Python bindings alike:
// the single or team job of the scenario, with the scenario attached to the result (for viewers),
// and an InvalidInput raised after reading (a derived check: a grid from the bounds, a formation
// from the separation) naming the scenario's file, as the reader's errors do.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"

namespace slung::jobs {

/// plan_single or plan_team. `file` names the scenario in messages (the reader's `source`).
Result run_plan(const Scenario& sc, const std::string& file);

/// simulate_single or simulate_team; `baseline` as simulate_team's (InvalidInput naming
/// --baseline for a single-vehicle scenario or an unknown name).
Result run_simulate(const Scenario& sc, std::uint64_t seed, const std::string& baseline, const std::string& file);

/// bench_single or bench_team, errors named as above.
nlohmann::json run_bench(const Scenario& sc, int repeats, const std::string& file);

}  // namespace slung::jobs
