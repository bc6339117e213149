#pragma once
// Strict YAML reader for `slung-scenario/1` (docs/formats.md). Every problem throws
// slung::InvalidInput whose field() is the dotted key path and whose what() reads
// "<file>: <key>: <reason>".
#include <string>

#include <nlohmann/json.hpp>

#include "slung/core/scenario.hpp"

namespace slung::io {

/// Parse and validate a scenario file. Throws InvalidInput (missing file, YAML syntax error,
/// unknown key, wrong type, NaN/Inf, non-positive mass or length, start/goal inside an obstacle...).
Scenario load_scenario(const std::string& path);

/// Same, from text; `source` names the origin in messages.
Scenario parse_scenario(const std::string& yaml_text, const std::string& source = "<string>");

/// Normalized scenario as JSON (same keys as the YAML, defaults filled in), embedded in results.
nlohmann::json scenario_to_json(const Scenario& sc);

}  // namespace slung::io
