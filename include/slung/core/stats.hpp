#pragma once
// Summary statistics of timings and errors, as printed by `slung bench` and stored in results.
#include <vector>

#include <nlohmann/json.hpp>

namespace slung {

/// {"median", "mean", "min", "max", "count"} of the values (an empty object for no values).
nlohmann::json summary_stats(std::vector<double> values);

}  // namespace slung
