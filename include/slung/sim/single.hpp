#pragma once
// Single-vehicle jobs behind the CLI: plan once (with a dense independent check), fly the closed
// loop (planner 10 Hz, MPC 100 Hz, truth model >= 1 kHz), and benchmark.
#include <cstdint>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/plan/planner.hpp"

namespace slung::sim {

/// Trajectory of model states (vehicle attitude from roll~/pitch~ at zero yaw, thrust from the
/// inputs, cable tension on the load from the taut-cable model).
Trajectory to_trajectory(const model::SlungFirstOrder& m, double t0, double dt, const std::vector<model::State>& x,
                         const std::vector<model::Input>& u);

/// Dense check of a single-vehicle trajectory against the TRUE geometry (independent of the
/// planner's safety ellipsoids): clearances per obstacle, floor, cable tension, thrust and tilt.
struct SingleCheck {
  bool ok = true;
  std::string failure;          // first failed check, human readable
  SingleCheckMetrics metrics;   // min clearances, min tension, max tilt, thrust range...
};
SingleCheck check_single(const Scenario& sc, const Trajectory& tr);

/// `slung plan`: one cold solve from the start at rest, densely checked.
Result plan_single(const Scenario& sc);

/// `slung simulate`: closed loop with noise/wind/mass mismatch seeded by `seed`.
Result simulate_single(const Scenario& sc, std::uint64_t seed);

/// `slung bench`: planner cold/warm and MPC step timings [ms] with median/mean/min/max.
nlohmann::json bench_single(const Scenario& sc, int repeats = 20);

}  // namespace slung::sim
