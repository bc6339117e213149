// End-to-end tests of the `slung` program: the examples fly, bad input gives exit code 2 with a
// message naming the key and writes nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using slung::test::CliRun;
CliRun run(const std::string& args) { return slung::test::run_cli(args); }

fs::path tmpdir() {
  const fs::path d = fs::temp_directory_path() / ("slung-cli-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string example(const char* name) { return std::string(SLUNG_SOURCE_DIR) + "/examples/" + name; }

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

const char* kValid = R"(format: slung-scenario/1
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [2, 0, 1.0]}
obstacles:
  - {shape: ellipsoid, center: [1, 2, 1.5], semi_axes: [0.3, 0.3, 0.3]}
)";

}  // namespace

// A single-vehicle flight result: reached and held, the cable taut, no collision with the true
// geometry, above the floor, and tracked within `max_load_rmse` [m].
void expect_flown_safely(const nlohmann::json& j, double max_load_rmse) {
  EXPECT_EQ(j["status"], "reached");
  const auto& m = j["metrics"];
  EXPECT_TRUE(m["goal_reached"].get<bool>());
  EXPECT_TRUE(m["taut"].get<bool>());
  EXPECT_GT(m["min_cable_tension"].get<double>(), 0.0);
  EXPECT_GE(m["min_floor_clearance"].get<double>(), 0.0);
  for (const char* body : {"vehicle", "cable", "load"}) {
    if (!m["min_clearance"][body].is_null()) {
      EXPECT_GT(m["min_clearance"][body].get<double>(), 0.0) << body;
    }
  }
  EXPECT_LT(m["load_rmse"].get<double>(), max_load_rmse);
}

class SingleExample : public ::testing::TestWithParam<const char*> {};

// Acceptance: each example flies in `slung simulate` with no collision (true geometry), a taut
// cable and the goal reached; the result follows slung-result/1.
TEST_P(SingleExample, FliesInSimulate) {
  const fs::path out = tmpdir() / (std::string(GetParam()) + ".json");
  const CliRun r = run("simulate " + example(GetParam()) + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = read_json(out);
  EXPECT_EQ(j["format"], "slung-result/1");
  expect_flown_safely(j, 0.1);
  // Samples are uniform with a step <= 0.01 s and reference has the same shape.
  const auto& t = j["trajectory"]["t"];
  ASSERT_GT(t.size(), 10u);
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_LE(t[i].get<double>() - t[i - 1].get<double>(), 0.01 + 1e-9);
  EXPECT_EQ(j["reference"]["t"].size(), t.size());
  EXPECT_EQ(j["trajectory"]["vehicles"][0]["attitude_wxyz"].size(), t.size());
  EXPECT_FALSE(j["scenario"]["obstacles"].is_null());
}

INSTANTIATE_TEST_SUITE_P(Examples, SingleExample, ::testing::Values("gap.yaml", "zigzag.yaml", "free.yaml"));

// The time-delay planning model (vehicle.attitude_model: time_delay, seed (2.8)) plans each
// example (densely checked) and flies it: reached, no collision, taut (issue #13).
class TimeDelayExample : public ::testing::TestWithParam<const char*> {};

TEST_P(TimeDelayExample, PlansAndFlies) {
  std::ifstream in(example(GetParam()));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::size_t at = yaml.find("vehicle: {");
  ASSERT_NE(at, std::string::npos);
  yaml.insert(at + std::string("vehicle: {").size(), "attitude_model: time_delay, ");
  const fs::path sc = tmpdir() / (std::string("td_") + GetParam());
  std::ofstream(sc) << yaml;
  const fs::path plan = tmpdir() / (std::string("td_plan_") + GetParam() + ".json");
  const CliRun p = run("plan " + sc.string() + " -o " + plan.string());
  ASSERT_EQ(p.code, 0) << p.output;
  const auto jp = read_json(plan);
  EXPECT_EQ(jp["status"], "solved");
  EXPECT_EQ(jp["metrics"]["dense_check"], "passed");
  EXPECT_EQ(jp["scenario"]["vehicle"]["attitude_model"], "time_delay");
  const fs::path out = tmpdir() / (std::string("td_sim_") + GetParam() + ".json");
  const CliRun r = run("simulate " + sc.string() + " -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  expect_flown_safely(read_json(out), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Examples, TimeDelayExample, ::testing::Values("gap.yaml", "zigzag.yaml", "free.yaml"));

TEST(Cli, PlanWritesADenselyCheckedResult) {
  const fs::path out = tmpdir() / "plan.json";
  const CliRun r = run("plan " + example("gap.yaml") + " -o " + out.string());
  // The gap example plans: a failing planner fails this test (it used to pass either way).
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = read_json(out);
  EXPECT_EQ(j["command"], "plan");
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(j["metrics"]["dense_check"], "passed");
  // A complete plan: it ends at the goal at rest (the default tolerances, 0.05 m and 0.05 m/s).
  EXPECT_LE(j["metrics"]["final_goal_distance"].get<double>(), 0.05);
  EXPECT_LE(j["metrics"]["final_speed"].get<double>(), 0.05);
}

TEST(Cli, SimulateIsReproduciblePerSeed) {
  const fs::path a = tmpdir() / "a.json", b = tmpdir() / "b.json", c = tmpdir() / "c.json";
  ASSERT_EQ(run("simulate " + example("free.yaml") + " --seed 7 -o " + a.string()).code, 0);
  ASSERT_EQ(run("simulate " + example("free.yaml") + " --seed 7 -o " + b.string()).code, 0);
  ASSERT_EQ(run("simulate " + example("free.yaml") + " --seed 8 -o " + c.string()).code, 0);
  const auto ja = read_json(a), jb = read_json(b), jc = read_json(c);
  EXPECT_EQ(ja["trajectory"], jb["trajectory"]);
  EXPECT_NE(ja["trajectory"], jc["trajectory"]);
}

struct BadCase {
  const char* name;
  std::string yaml;
  const char* key;
};

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, ExitCode2NamesTheKeyAndWritesNothing) {
  const BadCase& bc = GetParam();
  const fs::path dir = tmpdir();
  const fs::path in = dir / (std::string(bc.name) + ".yaml"), out = dir / (std::string(bc.name) + ".json");
  { std::ofstream(in) << bc.yaml; }
  fs::remove(out);
  for (const char* cmd : {"plan", "simulate"}) {
    const CliRun r = run(std::string(cmd) + " " + in.string() + " -o " + out.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(bc.key), std::string::npos) << "message should name '" << bc.key << "': " << r.output;
    EXPECT_NE(r.output.find(in.filename().string()), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

std::string replace(std::string s, const std::string& a, const std::string& b) {
  const auto i = s.find(a);
  return i == std::string::npos ? s : s.replace(i, a.size(), b);
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, BadScenario,
    ::testing::Values(
        BadCase{"missing_section", replace(kValid, "load: {mass: 0.152, radius: 0.05}\n", ""), "load"},
        BadCase{"wrong_type", replace(kValid, "mass: 2.473", "mass: heavy"), "vehicle.mass"},
        BadCase{"negative_mass", replace(kValid, "mass: 0.152", "mass: -0.152"), "load.mass"},
        BadCase{"zero_length", replace(kValid, "length: 1.2", "length: 0"), "cable.length"},
        BadCase{"nan", replace(kValid, "radius: 0.35", "radius: .nan"), "vehicle.radius"},
        BadCase{"unknown_key", replace(kValid, "radius: 0.35", "radius: 0.35, colour: red"), "vehicle.colour"},
        BadCase{"unknown_shape", replace(kValid, "shape: ellipsoid", "shape: torus"), "obstacles"},
        BadCase{"goal_inside", replace(kValid, "center: [1, 2, 1.5]", "center: [2, 0, 1.0]"), "goal.load_position"},
        BadCase{"start_inside", replace(kValid, "center: [1, 2, 1.5]", "center: [0, 0, 1.0]"), "start.load_position"},
        BadCase{"yaml_syntax", replace(kValid, "cable: {length: 1.2, radius: 0.1}", "cable: {length: 1.2, radius: [0.1}"),
                "YAML syntax error at line 5"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(Cli, MissingFileAndBadOptions) {
  EXPECT_EQ(run("plan /nonexistent/scenario.yaml -o /tmp/x.json").code, 2);
  EXPECT_EQ(run("plan " + example("gap.yaml") + " -o /nonexistent/dir/out.json").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("simulate " + example("gap.yaml") + " --baseline formation -o /tmp/x.json").code, 2);
  // seeds are 0 .. 2^64 - 1: no wrap-around of negative or too large values
  for (const char* bad : {"-1", "18446744073709551616", "7x", "+3"}) {
    const auto r = run("simulate " + example("gap.yaml") + " --seed " + bad + " -o /tmp/x.json");
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.output.find("--seed"), std::string::npos) << r.output;
  }
}

TEST(Cli, ViewRejectsNonResults) {
  const fs::path d = tmpdir();
  { std::ofstream(d / "not.json") << "{\"format\": \"something-else/1\"}"; }
  { std::ofstream(d / "broken.json") << "{not json"; }
  EXPECT_EQ(run("view " + (d / "not.json").string() + " -o " + (d / "v.html").string()).code, 2);
  EXPECT_EQ(run("view " + (d / "broken.json").string() + " -o " + (d / "v.html").string()).code, 2);
  EXPECT_FALSE(fs::exists(d / "v.html"));
}

// Output paths are checked before any work (#12): -o equal to --html or to the input, a folder as
// an output, are exit-2 errors naming the option, and nothing is written or overwritten.
TEST(Cli, OutputPathsThatCannotWorkAreRejectedBeforeAnyWork) {
  const fs::path d = tmpdir() / "outputs";
  fs::create_directories(d);
  const fs::path sc = d / "free.yaml";
  fs::copy_file(example("free.yaml"), sc, fs::copy_options::overwrite_existing);
  const std::string before = [&] {
    std::ifstream in(sc);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const fs::path out = d / "r.json";
  struct Case {
    std::string args, option;
  } cases[] = {
      {"plan " + sc.string() + " -o " + out.string() + " --html " + out.string(), "--html"},
      {"plan " + sc.string() + " -o " + sc.string(), "--output"},
      {"simulate " + sc.string() + " -o " + out.string() + " --html " + sc.string(), "--html"},
      {"plan " + sc.string() + " -o " + out.string() + " --html " + d.string(), "--html"},
      {"plan " + sc.string() + " -o " + d.string(), "--output"},
  };
  for (const auto& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.option), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  std::ifstream in(sc);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), before) << "the scenario was overwritten";
  // A result whose `format` is not a string is invalid input (exit 2), not an internal error.
  const fs::path bad = d / "bad.json";
  std::ofstream(bad) << R"({"format": 5})";
  const CliRun v = run("view " + bad.string() + " -o " + (d / "v.html").string());
  EXPECT_EQ(v.code, 2) << v.output;
  EXPECT_NE(v.output.find("format"), std::string::npos) << v.output;
}

// -o - and -o /dev/stdout write the JSON to standard output (no temporary file and rename) and
// the summary to standard error.
TEST(Cli, OutputToStdoutIsPureJson) {
  for (const char* target : {"-", "/dev/stdout"}) {
    const std::string cmd =
        std::string(SLUNG_CLI) + " plan " + example("free.yaml") + " -o " + target + " 2>/dev/null";
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    while (p && fgets(buf, sizeof buf, p)) out += buf;
    const int status = p ? pclose(p) : -1;
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << target;
    const auto j = nlohmann::json::parse(out);
    EXPECT_EQ(j["format"], "slung-result/1");
    EXPECT_EQ(j["status"], "solved");
  }
  EXPECT_FALSE(fs::exists("-"));
  const CliRun h = run("plan " + example("free.yaml") + " -o " + (tmpdir() / "h.json").string() + " --html -");
  EXPECT_EQ(h.code, 2) << h.output;
  EXPECT_NE(h.output.find("--html"), std::string::npos) << h.output;
}

// --time-limit (#12): every long command stops at its budget with status time_limit, exit 1, and
// a written result holding what was done; the default budgets leave normal runs alone.
TEST(Cli, TimeLimitStopsWithAWrittenResult) {
  const fs::path d = tmpdir() / "time_limit";
  fs::create_directories(d);
  struct Case {
    std::string args;
    bool trajectory;  // a partial trajectory is expected in the result
  } cases[] = {
      {"plan " + example("gap.yaml") + " --time-limit 0.002", false},
      {"simulate " + example("gap.yaml") + " --time-limit 0.02", true},
      {"simulate " + example("team_cluttered.yaml") + " --time-limit 0.05", false},
      {"plan " + example("team_four.yaml") + " --time-limit 0.005", false},
      {"plan " + (d / "wide.yaml").string() + " --time-limit 0.5", false},
  };
  // A world 1 km wide: the team's grid maps alone take seconds (found by the contract harness:
  // 7.9 s under a 2 s limit); the map and A* loops check the deadline too.
  {
    std::ifstream in(example("team_four.yaml"));
    std::string y((std::istreambuf_iterator<char>(in)), {});
    const std::string from = "[[-1.5, -3.5, 0], [14, 4, 3]]";
    ASSERT_NE(y.find(from), std::string::npos);
    y.replace(y.find(from), from.size(), "[[-1.5, -3.5, 0], [14, 1000, 3]]");
    std::ofstream(d / "wide.yaml") << y;
  }
  int k = 0;
  for (const auto& c : cases) {
    const fs::path out = d / ("r" + std::to_string(k++) + ".json");
    const auto t0 = std::chrono::steady_clock::now();
    const CliRun r = run(c.args + " -o " + out.string());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.output;
    EXPECT_LT(s, 3.0) << c.args;  // the budget plus start-up and writing, on a loaded machine
    ASSERT_TRUE(fs::exists(out)) << c.args;
    const auto j = read_json(out);
    EXPECT_EQ(j["status"], "time_limit") << c.args << ": " << j["message"];
    EXPECT_NE(j["message"].get<std::string>().find("--time-limit"), std::string::npos) << j["message"];
    if (c.trajectory) {
      EXPECT_GT(j["trajectory"]["t"].size(), 0u) << c.args;
    }
  }
  const CliRun bad = run("plan " + example("gap.yaml") + " --time-limit -1 -o " + (d / "bad.json").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--time-limit"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(d / "bad.json"));
  const CliRun b = run("bench " + example("team_cluttered.yaml") + " --time-limit 0.05 -n 50");
  EXPECT_EQ(b.code, 1) << b.output;
  EXPECT_NE(b.output.find("\"time_limit_reached\": true"), std::string::npos) << b.output;
}

// A result nested 80,000 levels deep is invalid input (exit 2), not a stack overflow (#12).
TEST(Cli, ViewRefusesDeeplyNestedJson) {
  const fs::path d = tmpdir();
  const fs::path deep = d / "deep.json";
  {
    std::ofstream f(deep);
    f << R"({"format": "slung-result/1", "x": )" << std::string(80000, '[') << std::string(80000, ']') << "}";
  }
  const CliRun r = run("view " + deep.string() + " -o " + (d / "deep.html").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("nested deeper"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "deep.html"));
}
