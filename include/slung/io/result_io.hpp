#pragma once
// Writer for `slung-result/1` JSON (docs/formats.md).
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "slung/core/result.hpp"

namespace slung::io {

nlohmann::json trajectory_to_json(const Trajectory& tr);
nlohmann::json result_to_json(const Result& r);

/// Nesting limit of a result file (a result is a few levels deep).
inline constexpr int kMaxResultDepth = 64;

/// Checks a parsed result against slung-result/1 (docs/formats.md): the standard keys and their
/// types, statuses, trajectory shapes (every per-sample array empty or as long as `t`, rows of 3
/// or 4 finite numbers, `t` not decreasing). Throws InvalidInput whose field() is the JSON path
/// and whose message starts with `source`.
void check_result(const nlohmann::json& j, const std::string& source = "result");

/// Parses and checks a result; errors (InvalidInput) name `source` and the JSON path.
nlohmann::json parse_result(std::string_view text, const std::string& source);

/// Reads, parses and checks a result file.
nlohmann::json load_result(const std::string& path);

/// Writes atomically (temporary file in the same folder, then rename): a failed write leaves
/// no partial file. Throws std::runtime_error on I/O failure.
void write_result(const std::string& path, const Result& r);

/// Writes text atomically (used for results and HTML pages). The path "-" writes to standard
/// output.
void write_file_atomic(const std::string& path, const std::string& contents);

/// Installs SIGINT/SIGTERM/SIGHUP handlers that remove the temporary file of a write in
/// progress, then end the process with the same signal (exit status 128 + signal). The CLI
/// calls it once at start; SIGKILL cannot be handled.
void install_temp_file_cleanup();

namespace detail {
/// Test hook: called once the temporary file of write_file_atomic is complete and before it is
/// renamed (nullptr: none). Tests raise a signal there to check the cleanup.
void set_write_hook_for_tests(void (*hook)());
}  // namespace detail

}  // namespace slung::io
