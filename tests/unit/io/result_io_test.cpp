// `slung-result/1` writer: structure, rounding, typed metrics/timing/extras, atomic writes.
#include "slung/io/result_io.hpp"
#include "slung/core/error.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace slung::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Trajectory make_trajectory(int n, int vehicles) {
  Trajectory tr;
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    tr.t.push_back(t);
    tr.load_position.emplace_back(t, 2 * t, 1.0);
    tr.load_velocity.emplace_back(1.0, 2.0, 0.0);
  }
  for (int i = 0; i < vehicles; ++i) {
    VehicleTrack v;
    CableTrack c;
    for (int k = 0; k < n; ++k) {
      v.position.emplace_back(i, 0.01 * k, 2.2);
      v.velocity.emplace_back(0, 1, 0);
      v.attitude.push_back(Quat(Eigen::AngleAxisd(0.1 * k, Vec3::UnitZ())));
      v.thrust.push_back(25.0 + i);
      c.tension.emplace_back(0, 0, 1.5 + i);
    }
    tr.vehicles.push_back(v);
    tr.cables.push_back(c);
  }
  return tr;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(ResultIo, TrajectoryStructure) {
  const Trajectory tr = make_trajectory(5, 2);
  const json j = trajectory_to_json(tr);
  ASSERT_EQ(j["t"].size(), 5u);
  EXPECT_DOUBLE_EQ(j["t"][3].get<double>(), 0.03);
  EXPECT_EQ(j["load"]["position"].size(), 5u);
  EXPECT_EQ(j["load"]["position"][4], json::array({0.04, 0.08, 1.0}));
  EXPECT_EQ(j["load"]["velocity"][0], json::array({1.0, 2.0, 0.0}));
  ASSERT_EQ(j["vehicles"].size(), 2u);
  EXPECT_EQ(j["vehicles"][1]["position"][0], json::array({1.0, 0.0, 2.2}));
  EXPECT_DOUBLE_EQ(j["vehicles"][1]["thrust"][2].get<double>(), 26.0);
  // Quaternion order w, x, y, z.
  const json q = j["vehicles"][0]["attitude_wxyz"][2];
  ASSERT_EQ(q.size(), 4u);
  EXPECT_NEAR(q[0].get<double>(), std::cos(0.1), 1e-9);
  EXPECT_NEAR(q[3].get<double>(), std::sin(0.1), 1e-9);
  EXPECT_DOUBLE_EQ(q[1].get<double>(), 0.0);
  ASSERT_EQ(j["cables"].size(), 2u);
  EXPECT_EQ(j["cables"][1]["tension"][4], json::array({0.0, 0.0, 2.5}));
}

TEST(ResultIo, MismatchedTrackLengthIsALogicError) {
  Trajectory tr = make_trajectory(5, 1);
  tr.vehicles[0].thrust.pop_back();
  EXPECT_THROW(trajectory_to_json(tr), std::logic_error);
  Trajectory empty_tracks = make_trajectory(5, 1);
  empty_tracks.vehicles[0].thrust.clear();  // not recorded: allowed
  EXPECT_NO_THROW(trajectory_to_json(empty_tracks));
}

TEST(ResultIo, ResultStructureAndRoundTripThroughText) {
  Result r;
  r.system = "single";
  r.command = "plan";
  r.status = Status::Solved;
  r.message = "solved";
  r.timing = SinglePlanTiming{12.5};
  SinglePlanMetrics m;
  m.final_goal_distance = 0.123456789012345;
  m.min_clearance.vehicle = 0.5;  // cable and load: no value (null)
  m.min_clearance.per_obstacle.push_back({0, "post", 0.5, 0.6, 0.7});
  m.dense_check = "passed";
  r.metrics = m;
  Scenario sc;
  sc.name = "gap";
  r.scenario = sc;
  r.trajectory = make_trajectory(4, 1);
  r.reference = make_trajectory(4, 1);
  const json j = result_to_json(r);
  const json back = json::parse(j.dump());  // the text form parses to the same document
  EXPECT_EQ(back, j);
  EXPECT_EQ(back["format"], "slung-result/1");
  EXPECT_EQ(back["system"], "single");
  EXPECT_EQ(back["command"], "plan");
  EXPECT_EQ(back["status"], "solved");
  EXPECT_EQ(back["message"], "solved");
  EXPECT_DOUBLE_EQ(back["timing"]["planner_ms"].get<double>(), 12.5);
  EXPECT_TRUE(back["metrics"]["min_clearance"]["cable"].is_null());  // a value that does not exist
  EXPECT_DOUBLE_EQ(back["metrics"]["min_clearance"]["vehicle"].get<double>(), 0.5);
  EXPECT_EQ(back["metrics"]["min_clearance"]["per_obstacle"][0]["name"], "post");
  EXPECT_DOUBLE_EQ(back["metrics"]["final_goal_distance"].get<double>(), 0.123456789);  // 9 significant digits
  EXPECT_EQ(back["metrics"]["dense_check"], "passed");
  EXPECT_EQ(back["scenario"]["name"], "gap");
  EXPECT_EQ(back["trajectory"]["t"].size(), 4u);
  EXPECT_EQ(back["reference"], back["trajectory"]);
  for (const char* key : {"format", "system", "command", "status", "message", "timing", "metrics", "scenario",
                          "trajectory", "reference"})
    EXPECT_TRUE(back.contains(key)) << key;

  r.reference.reset();
  EXPECT_FALSE(result_to_json(r).contains("reference"));
}

TEST(ResultIo, UnsetMetricsTimingAndScenarioAreEmptyObjects) {
  const json j = result_to_json(Result{});
  for (const char* key : {"timing", "metrics", "scenario"}) EXPECT_EQ(j[key], json::object()) << key;
  SingleSimTiming t;  // no replan and no MPC tick timed
  Result r;
  r.timing = t;
  EXPECT_EQ(result_to_json(r)["timing"], json({{"planner_ms", json::object()}, {"mpc_ms", json::object()}}));
}

TEST(ResultIo, NumbersAreRoundedToNineSignificantDigits) {
  Result r;
  SinglePlanMetrics m;
  m.final_goal_distance = 1.0 / 3.0;
  m.final_speed = 123456.7890123;
  m.min_floor_clearance = -2.5e-7 / 3.0;
  m.min_cable_tension = 1e300;
  m.planner.iterations = 7;
  m.max_tilt_deg = std::numeric_limits<double>::infinity();
  r.metrics = m;
  const json j = result_to_json(r);
  EXPECT_EQ(j["metrics"]["final_goal_distance"].dump(), "0.333333333");
  EXPECT_EQ(j["metrics"]["final_speed"].dump(), "123456.789");
  EXPECT_EQ(j["metrics"]["min_floor_clearance"].dump(), "-8.33333333e-08");
  EXPECT_EQ(j["metrics"]["min_cable_tension"].dump(), "1e+300");
  EXPECT_EQ(j["metrics"]["planner"]["iterations"].dump(), "7");  // integers untouched
  EXPECT_FALSE(j["metrics"].contains("max_tilt_deg"));
}

// Non-finite numbers never reach a result (#12): they are removed (a trajectory holding one is
// emptied, so that its arrays still line up), the status becomes numerical_error and the message
// names their JSON paths and what the command had reported.
TEST(ResultIo, NonFiniteValuesBecomeNumericalError) {
  Result r;
  r.system = "single";
  r.command = "plan";
  r.status = Status::Solved;
  r.message = "solved";
  SinglePlanMetrics m;
  m.min_clearance = {{0.1, 0.2, 0.3}, {}};  // no null anywhere
  m.planner.cost = std::numeric_limits<double>::quiet_NaN();
  m.planner.horizon_s = 2.0;
  r.metrics = m;
  r.trajectory = make_trajectory(4, 1);
  r.trajectory.load_position[2].y() = std::numeric_limits<double>::infinity();
  r.reference = make_trajectory(4, 1);
  const json j = result_to_json(r);
  EXPECT_EQ(j["status"], "numerical_error");
  const std::string msg = j["message"];
  EXPECT_NE(msg.find("metrics.planner.cost"), std::string::npos) << msg;
  EXPECT_NE(msg.find("trajectory.load.position[2][1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("solved"), std::string::npos) << msg;
  EXPECT_FALSE(j["metrics"]["planner"].contains("cost"));
  EXPECT_DOUBLE_EQ(j["metrics"]["planner"]["horizon_s"].get<double>(), 2.0);
  EXPECT_TRUE(j["trajectory"]["t"].empty());
  EXPECT_TRUE(j["trajectory"]["load"]["position"].empty());
  EXPECT_EQ(j["reference"]["t"].size(), 4u);  // untouched: finite
  // no null anywhere: the text has none
  EXPECT_EQ(j.dump().find("null"), std::string::npos) << j.dump();
  // the bare trajectory writer refuses instead
  EXPECT_THROW(trajectory_to_json(r.trajectory), std::domain_error);
}

TEST(ResultIo, ExtrasAreTopLevelKeysWrittenWhenSet) {
  Result r;
  EXPECT_FALSE(result_to_json(r).contains("corridors"));
  CorridorInfo c;
  c.segment = 2;
  c.t0 = 2.0;
  c.t1 = 3.0;
  c.boxes.push_back({Vec3(0, 0, 0), Vec3(1, 1, 1)});
  r.extras.corridors = std::vector<CorridorInfo>{c};
  r.extras.tension_bounds = TensionBounds{1.0, std::nullopt};
  r.extras.sectors = std::vector<SectorInfo>{};
  const json j = result_to_json(r);
  EXPECT_EQ(j["corridors"][0]["segment"], 2);
  EXPECT_EQ(j["corridors"][0]["boxes"][0]["max"], json::array({1.0, 1.0, 1.0}));
  EXPECT_FALSE(j["corridors"][0].contains("polytopes"));
  EXPECT_TRUE(j["tension_bounds"]["max"].is_null());  // no upper bound
  EXPECT_EQ(j["sectors"], json::array());
  EXPECT_FALSE(j.contains("extras"));
  EXPECT_FALSE(j.contains("elastic_diagnosis"));
}

TEST(ResultIo, WriteResultProducesParseableFile) {
  const fs::path dir = fresh_dir("slung_result_io_write");
  const std::string path = (dir / "out.json").string();
  Result r;
  r.trajectory = make_trajectory(3, 1);
  write_result(path, r);
  const json j = json::parse(read_text(path));
  EXPECT_EQ(j, result_to_json(r));
  // Overwrites an existing file, and leaves no temporary behind.
  r.message = "second";
  write_result(path, r);
  EXPECT_EQ(json::parse(read_text(path))["message"], "second");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "out.json");
  }
  EXPECT_EQ(files, 1);
}

TEST(ResultIo, AtomicWriteFailsCleanlyWhenTheDirectoryIsMissing) {
  const fs::path dir = fresh_dir("slung_result_io_missing");
  const fs::path path = dir / "no_such_dir" / "out.json";
  try {
    write_file_atomic(path.string(), "hello");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir));  // no temporary left over either
}

TEST(ResultIo, AtomicWriteFailureKeepsTheOldFile) {
  // The target is a directory: rename fails; the temporary is removed and nothing is clobbered.
  const fs::path dir = fresh_dir("slung_result_io_rename");
  const fs::path target = dir / "taken";
  fs::create_directories(target / "inner");
  EXPECT_THROW(write_file_atomic(target.string(), "data"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(target / "inner"));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(ResultIo, AtomicWriteExactContents) {
  const fs::path dir = fresh_dir("slung_result_io_exact");
  const std::string path = (dir / "page.html").string();
  static const char kRaw[] = "<html>\n\xc3\xa9\0tail";
  const std::string text(kRaw, sizeof kRaw - 1);  // embedded NUL and UTF-8 survive
  write_file_atomic(path, text);
  std::ifstream in(path, std::ios::binary);
  const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(got, text);
  write_file_atomic(path, "");
  EXPECT_EQ(fs::file_size(path), 0u);
}

#if !defined(_WIN32)
// A process killed by SIGTERM (or SIGINT) while the temporary file exists removes it: neither the
// old file nor a temporary survives half-written (#12). The signal is raised from the test hook
// between the complete temporary and the rename.
TEST(ResultIoDeathTest, SignalDuringWriteRemovesTheTemporary) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (const int sig : {SIGTERM, SIGINT}) {
    const fs::path dir = fresh_dir("slung_result_io_signal");
    const fs::path path = dir / "out.json";
    {
      std::ofstream old(path);
      old << "old contents";
    }
    EXPECT_EXIT(
        {
          install_temp_file_cleanup();
          static int s_sig;
          s_sig = sig;
          detail::set_write_hook_for_tests([] { std::raise(s_sig); });
          write_file_atomic(path.string(), "new contents");
          std::exit(0);  // not reached
        },
        ::testing::KilledBySignal(sig), "");
    int entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      ++entries;
      EXPECT_EQ(e.path().filename(), "out.json") << "left behind: " << e.path();
    }
    EXPECT_EQ(entries, 1);
    std::ifstream in(path);
    const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(got, "old contents");
  }
}
#endif

TEST(ResultIo, DashWritesToStandardOutput) {
  ::testing::internal::CaptureStdout();
  write_file_atomic("-", "{\"a\": 1}\n");
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "{\"a\": 1}\n");
}

// The reader (slung view, scripts): a written result reads back; every malformed class is an
// InvalidInput whose field() is the JSON path and whose message names the file (#12).
TEST(ResultRead, ChecksTypesAndShapesWithTheJsonPath) {
  Result r;
  r.system = "team";
  r.command = "plan";
  r.status = Status::Solved;
  r.message = "solved";
  r.trajectory = make_trajectory(4, 2);
  r.reference = make_trajectory(3, 2);
  const json good = result_to_json(r);
  EXPECT_NO_THROW(check_result(good));
  EXPECT_NO_THROW(parse_result(good.dump(), "r.json"));
  struct Case {
    const char* pointer;  // JSON pointer of the value to replace (or remove, if `value` is discarded)
    json value;
    const char* field;
  } cases[] = {
      {"/format", "slung-result/2", "format"},
      {"/system", 3, "system"},
      {"/status", "great", "status"},
      {"/message", json::array(), "message"},
      {"/metrics", "x", "metrics"},
      {"/trajectory/t/2", "0.5", "trajectory.t[2]"},
      {"/trajectory/t/2", 0.0, "trajectory.t[2]"},  // decreasing
      {"/trajectory/load/position/1", json::array({1.0, 2.0}), "trajectory.load.position[1]"},
      {"/trajectory/load/velocity", json::array({json::array({1.0, 2.0, 3.0})}), "trajectory.load.velocity"},
      {"/trajectory/vehicles/1/attitude_wxyz/0/3", nullptr, "trajectory.vehicles[1].attitude_wxyz[0][3]"},
      {"/trajectory/vehicles/0/thrust", json::array({1.0}), "trajectory.vehicles[0].thrust"},
      {"/trajectory/cables/1", 5, "trajectory.cables[1]"},
      {"/reference/t", json::object(), "reference.t"},
      {"/trajectory/vehicles", json::object(), "trajectory.vehicles"},
  };
  for (const auto& c : cases) {
    json bad = good;
    bad[json::json_pointer(c.pointer)] = c.value;
    try {
      parse_result(bad.dump(), "r.json");
      ADD_FAILURE() << c.pointer << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("r.json: ", 0), 0u) << e.what();
    }
  }
  json missing = good;
  missing.erase("trajectory");
  EXPECT_THROW(check_result(missing), InvalidInput);
  // 7e588 overflows a double: nlohmann throws out_of_range, not parse_error (found by fuzz_result)
  for (const std::string& text : {std::string("{"), std::string("{\"format\": 7e588}"), std::string(100, '[') + std::string(100, ']'), std::string("[]")})
    EXPECT_THROW(parse_result(text, "r.json"), InvalidInput) << text.substr(0, 20);
}

}  // namespace
}  // namespace slung::io
