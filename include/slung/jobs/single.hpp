#pragma once
// Single-vehicle jobs behind the CLI (`system: single`): plan once (with a dense independent
// check), fly the closed loop (sim::fly_single: planner 10 Hz, MPC 100 Hz, truth model >= 1 kHz),
// and benchmark.
#include <cstdint>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"

namespace slung::jobs {

/// `slung plan`: one complete solve from the start at rest (plan::plan_to_goal), densely checked
/// (sim::check_single).
Result plan_single(const Scenario& sc);

/// `slung simulate`: the closed loop sim::fly_single with noise/wind/mass mismatch seeded by `seed`.
Result simulate_single(const Scenario& sc, std::uint64_t seed);

/// `slung bench`: planner cold/warm and MPC step timings [ms] with median/mean/min/max.
nlohmann::json bench_single(const Scenario& sc, int repeats = 20);

}  // namespace slung::jobs
