#pragma once
// Summary statistics of timings and errors as JSON, as printed by `slung bench` (results hold
// the typed SummaryStats of slung/core/metrics.hpp).
#include <vector>

#include <nlohmann/json.hpp>

namespace slung {

/// summarize() as {"median", "mean", "min", "max", "count"} of the values (an empty object for no values).
nlohmann::json summary_stats(std::vector<double> values);

}  // namespace slung
