#pragma once
// Writer for `slung-result/1` JSON (docs/formats.md).
#include <string>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"

namespace slung::io {

nlohmann::json trajectory_to_json(const Trajectory& tr);
nlohmann::json result_to_json(const Result& r);

/// Writes atomically (temporary file in the same folder, then rename): a failed write leaves
/// no partial file. Throws std::runtime_error on I/O failure.
void write_result(const std::string& path, const Result& r);

/// Writes text atomically (used for results and HTML pages).
void write_file_atomic(const std::string& path, const std::string& contents);

}  // namespace slung::io
