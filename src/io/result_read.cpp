// Reader of `slung-result/1` JSON: parse with a nesting limit, then check types and shapes
// (docs/formats.md). What `slung view` and the tools that script against results rely on.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/core/status.hpp"
#include "slung/io/result_io.hpp"

namespace slung::io {
namespace {

using nlohmann::json;

constexpr Status kStatuses[] = {Status::Solved,        Status::MaxIterations,  Status::TimeLimit, Status::Infeasible,
                                Status::Stalled,       Status::GoalNotReached, Status::NumericalError,
                                Status::InvalidInput,  Status::Reached,        Status::Collision, Status::Slack,
                                Status::NotReached,    Status::Diverged};

struct ShapeError {
  std::string path, what;
};

[[noreturn]] void bad(const std::string& path, const std::string& what) { throw ShapeError{path, what}; }

const json& member(const json& obj, const std::string& path, const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) bad(path.empty() ? key : path + "." + key, "missing");
  return *it;
}

void expect_object(const json& j, const std::string& path) {
  if (!j.is_object()) bad(path, fmt::format("expected an object, got {}", j.type_name()));
}

void expect_string(const json& j, const std::string& path) {
  if (!j.is_string()) bad(path, fmt::format("expected a string, got {}", j.type_name()));
}

double finite_number(const json& j, const std::string& path) {
  if (!j.is_number()) bad(path, fmt::format("expected a number, got {}", j.type_name()));
  const double x = j.get<double>();
  if (!std::isfinite(x)) bad(path, "not finite");
  return x;
}

/// An array of n rows (n = `rows`, or any when rows < 0) of `width` finite numbers (width 0: a
/// plain array of numbers). Returns its length.
std::size_t rows_of(const json& j, const std::string& path, std::ptrdiff_t rows, int width) {
  if (!j.is_array()) bad(path, fmt::format("expected an array, got {}", j.type_name()));
  if (rows >= 0 && !j.empty() && j.size() != static_cast<std::size_t>(rows))
    bad(path, fmt::format("{} samples, but t has {}", j.size(), rows));
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string p = fmt::format("{}[{}]", path, i);
    if (width == 0) {
      finite_number(j[i], p);
      continue;
    }
    if (!j[i].is_array() || j[i].size() != static_cast<std::size_t>(width))
      bad(p, fmt::format("expected {} numbers", width));
    for (int k = 0; k < width; ++k) finite_number(j[i][static_cast<std::size_t>(k)], fmt::format("{}[{}]", p, k));
  }
  return j.size();
}

void check_trajectory(const json& tr, const std::string& path) {
  expect_object(tr, path);
  const json& t = member(tr, path, "t");
  const auto n = static_cast<std::ptrdiff_t>(rows_of(t, path + ".t", -1, 0));
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i].get<double>() < t[i - 1].get<double>()) bad(fmt::format("{}.t[{}]", path, i), "times must not decrease");
  const json& load = member(tr, path, "load");
  expect_object(load, path + ".load");
  rows_of(member(load, path + ".load", "position"), path + ".load.position", n, 3);
  rows_of(member(load, path + ".load", "velocity"), path + ".load.velocity", n, 3);
  const json& vehicles = member(tr, path, "vehicles");
  if (!vehicles.is_array()) bad(path + ".vehicles", "expected an array");
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const std::string p = fmt::format("{}.vehicles[{}]", path, i);
    expect_object(vehicles[i], p);
    rows_of(member(vehicles[i], p, "position"), p + ".position", n, 3);
    rows_of(member(vehicles[i], p, "velocity"), p + ".velocity", n, 3);
    rows_of(member(vehicles[i], p, "attitude_wxyz"), p + ".attitude_wxyz", n, 4);
    rows_of(member(vehicles[i], p, "thrust"), p + ".thrust", n, 0);
  }
  const json& cables = member(tr, path, "cables");
  if (!cables.is_array()) bad(path + ".cables", "expected an array");
  for (std::size_t i = 0; i < cables.size(); ++i) {
    const std::string p = fmt::format("{}.cables[{}]", path, i);
    expect_object(cables[i], p);
    rows_of(member(cables[i], p, "tension"), p + ".tension", n, 3);
  }
}

void check_shape(const json& j) {
  expect_object(j, "(result)");
  const json& format = member(j, "", "format");
  if (!format.is_string() || format.get<std::string>() != "slung-result/1") bad("format", "expected 'slung-result/1'");
  const json& system = member(j, "", "system");
  if (!system.is_string() || (system != "single" && system != "team")) bad("system", "expected 'single' or 'team'");
  expect_string(member(j, "", "command"), "command");
  const json& status = member(j, "", "status");
  expect_string(status, "status");
  bool known = false;
  for (Status s : kStatuses) known = known || status.get<std::string>() == to_string(s);
  if (!known) bad("status", fmt::format("unknown status '{}'", status.get<std::string>()));
  expect_string(member(j, "", "message"), "message");
  for (const char* k : {"timing", "metrics", "scenario"}) expect_object(member(j, "", k), k);
  check_trajectory(member(j, "", "trajectory"), "trajectory");
  if (j.contains("reference")) check_trajectory(j["reference"], "reference");
}

}  // namespace

void check_result(const json& j, const std::string& source) {
  try {
    check_shape(j);
  } catch (const ShapeError& e) {
    throw InvalidFileInput(source, e.path, e.what);
  }
}

json parse_result(std::string_view text, const std::string& source) {
  // Nesting is limited while parsing: a result is a few levels deep, and a hostile file nested
  // 80,000 levels would overflow the stack in the recursive destructor and writer.
  struct TooDeep {};
  json j;
  try {
    j = json::parse(text.begin(), text.end(), [&](int depth, json::parse_event_t, json&) {
      if (depth > kMaxResultDepth) throw TooDeep{};
      return true;
    });
  } catch (const json::exception& e) {  // parse_error; out_of_range for a number beyond double
    throw InvalidInput("", fmt::format("{}: not valid JSON: {}", source, e.what()));
  } catch (const TooDeep&) {
    throw InvalidInput("", fmt::format("{}: nested deeper than {} levels (not a slung result)", source, kMaxResultDepth));
  }
  check_result(j, source);
  return j;
}

json load_result(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput("", fmt::format("{}: cannot open file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_result(ss.str(), path);
}

}  // namespace slung::io
