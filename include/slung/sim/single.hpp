#pragma once
// Single-vehicle simulation: the closed loop (planner 10 Hz, MPC 100 Hz, truth model >= 1 kHz) on
// the harness of slung/sim/closed_loop.hpp, and the model-trajectory conversion and dense check
// that the CLI jobs (slung/jobs/single.hpp: plan, simulate, bench) build on.
#include <cstdint>
#include <string>
#include <vector>

#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"

namespace slung::sim {

/// Trajectory of model states of model M (model::SlungFirstOrder: vehicle attitude from
/// roll~/pitch~; model::SlungTimeDelay: along the delivered force; zero yaw; thrust from the inputs,
/// cable tension on the load from the taut-cable model).
template <class M>
Trajectory to_trajectory(const M& m, double t0, double dt, const std::vector<model::State>& x,
                         const std::vector<model::Input>& u);

/// Dense check of a single-vehicle trajectory against the TRUE geometry (independent of the
/// planner's safety ellipsoids): clearances per obstacle, floor, cable tension, thrust and tilt.
struct SingleCheck {
  bool ok = true;
  std::string failure;          // first failed check, human readable
  SingleCheckMetrics metrics;   // min clearances, min tension, max tilt, thrust range...
};
SingleCheck check_single(const Scenario& sc, const Trajectory& tr);

/// The closed loop of `slung simulate` (system single) with noise/wind/mass mismatch seeded by
/// `seed`: replanning, MPC, elastic truth model; trajectory (flown) and reference sampled at the
/// control rate, metrics, status reached | collision | slack | not_reached | diverged | time_limit.
/// Plans and controls with the scenario's vehicle.attitude_model.
Result fly_single(const Scenario& sc, std::uint64_t seed);

}  // namespace slung::sim
