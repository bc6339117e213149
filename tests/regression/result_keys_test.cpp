// Golden keys of `slung-result/1` (architecture issue): the viewer, the benchmarks and other
// tools read the result files by key, so the set of JSON key paths a command writes, with the
// type of each value (not the values: numbers change with the machine), is pinned here for a
// single plan, a single simulate, a team plan, a team simulate and a team simulate of the formation
// baseline of the examples.
// The golden files are tests/regression/golden/result_keys_<case>.txt, one line per path:
//   <path> <type>[|<type>...]
// where a path is dotted (`metrics.min_clearance.vehicle`), `[]` stands for every element of an
// array (types are the union over the elements), `*` for every key of an object whose keys are
// data (the replans' status counts), and a type is one of null, boolean, integer, number (a
// floating-point number, written with a '.' or an exponent), string, object, array.
// A deliberate change of the format re-records them (and updates docs/formats.md, the viewer):
//   SLUNG_GOLDEN_UPDATE=1 ./build/tests/test_regression --gtest_filter='ResultKeys*'
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using nlohmann::json;

// Objects whose keys are data, not format: their members are folded into `*`.
const std::set<std::string> kDataKeyed = {"metrics.planner_status_counts"};

const char* type_of(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "integer";
    case json::value_t::number_float: return "number";
    case json::value_t::string: return "string";
    case json::value_t::object: return "object";
    case json::value_t::array: return "array";
    default: return "other";
  }
}

void collect(const json& j, const std::string& path, std::map<std::string, std::set<std::string>>& out) {
  out[path].insert(type_of(j));
  if (j.is_object()) {
    const bool data_keyed = kDataKeyed.count(path) > 0;
    for (auto it = j.begin(); it != j.end(); ++it)
      collect(it.value(), (path.empty() ? "" : path + ".") + (data_keyed ? std::string("*") : it.key()), out);
  } else if (j.is_array()) {
    for (const json& e : j) collect(e, path + "[]", out);
  }
}

std::string key_table(const json& result) {
  std::map<std::string, std::set<std::string>> paths;
  for (auto it = result.begin(); it != result.end(); ++it) collect(it.value(), it.key(), paths);
  std::string s;
  for (const auto& [path, types] : paths) {
    s += path + " ";
    bool first = true;
    for (const std::string& t : types) {
      s += (first ? "" : "|") + t;
      first = false;
    }
    s += "\n";
  }
  return s;
}

struct KeysCase {
  const char* name;     // golden file: golden/result_keys_<name>.txt
  const char* command;  // CLI arguments before -o, the example relative to examples/
  const char* example;
  const char* status;   // expected status: the keys of a failed run differ
};

void PrintTo(const KeysCase& c, std::ostream* os) { *os << c.name; }

}  // namespace

class ResultKeys : public ::testing::TestWithParam<KeysCase> {};

TEST_P(ResultKeys, MatchTheGoldenKeyPaths) {
  const KeysCase& c = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("slung-keys-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / (std::string(c.name) + ".json");
  const auto r = slung::test::run_cli(std::string(c.command) + " " + SLUNG_SOURCE_DIR + "/examples/" + c.example +
                                      " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  json j;
  {
    std::ifstream in(out);
    j = json::parse(in);
  }
  ASSERT_EQ(j.at("status"), c.status);
  const std::string got = key_table(j);
  const fs::path golden =
      fs::path(SLUNG_SOURCE_DIR) / "tests" / "regression" / "golden" / ("result_keys_" + std::string(c.name) + ".txt");
  if (std::getenv("SLUNG_GOLDEN_UPDATE")) {
    fs::create_directories(golden.parent_path());
    std::ofstream(golden) << got;
  }
  std::ifstream in(golden);
  ASSERT_TRUE(in) << "missing golden file " << golden << " (record it with SLUNG_GOLDEN_UPDATE=1)";
  std::stringstream want;
  want << in.rdbuf();
  // Line by line, so that a failure names the paths that changed.
  std::set<std::string> want_lines, got_lines;
  std::string line;
  for (std::istringstream s(want.str()); std::getline(s, line);) want_lines.insert(line);
  for (std::istringstream s(got); std::getline(s, line);) got_lines.insert(line);
  for (const std::string& l : want_lines) EXPECT_TRUE(got_lines.count(l)) << "missing or changed: " << l;
  for (const std::string& l : got_lines) EXPECT_TRUE(want_lines.count(l)) << "new or changed: " << l;
  fs::remove(out);
}

INSTANTIATE_TEST_SUITE_P(Examples, ResultKeys,
                         ::testing::Values(KeysCase{"single_plan", "plan", "gap.yaml", "solved"},
                                           KeysCase{"single_simulate", "simulate", "gap.yaml", "reached"},
                                           KeysCase{"team_plan", "plan", "team_four.yaml", "solved"},
                                           KeysCase{"team_simulate", "simulate", "team_four.yaml", "reached"},
                                           KeysCase{"team_simulate_formation", "simulate --baseline formation",
                                                    "team_four.yaml", "reached"}),
                         [](const auto& info) { return std::string(info.param.name); });
