// Planning on maps end to end (`slung plan`): a point cloud of two pillars between start and goal
// (the zigzag example's layout), single and team, solved and densely checked against the points;
// malformed map files give exit code 2 naming the key, the file and the problem.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

fs::path tmpdir() {
  const fs::path d = fs::temp_directory_path() / ("slung-map-test-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Two vertical pillars (radius 0.3 m, 0 to 4 m) as points every 0.05 m, in an ascii PLY.
void write_pillars(const fs::path& p) {
  std::string body;
  int n = 0;
  for (const auto& [cx, cy] : {std::pair{2.0, 0.1}, std::pair{4.0, -0.2}})
    for (int k = 0; k <= 80; ++k)
      for (int i = 0; i < 38; ++i) {
        const double t = 2 * M_PI * i / 38;
        body += fmt::format("{} {} {}\n", cx + 0.3 * std::cos(t), cy + 0.3 * std::sin(t), 0.05 * k);
        ++n;
      }
  std::ofstream(p) << fmt::format("ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n{}",
                                  n, body);
}

const char* kSingle = R"(format: slung-scenario/1
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.3]}
goal: {load_position: [6, 0, 1.3]}
map: {point_cloud: pillars.ply, resolution: 0.05}
)";

const char* kTeam = R"(format: slung-scenario/1
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [6, 0, 1.0]}
world: {bounds: [[-1, -3, 0], [7, 3, 3]]}
map: {point_cloud: pillars.ply, resolution: 0.05}
)";

TEST(MapPlan, SingleAndTeamPlansOnAPointCloudPassTheDenseCheck) {
  const fs::path d = tmpdir();
  write_pillars(d / "pillars.ply");
  std::ofstream(d / "single.yaml") << kSingle;
  std::ofstream(d / "team.yaml") << kTeam;
  for (const char* which : {"single", "team"}) {
    SCOPED_TRACE(which);
    const auto r = slung::test::run_cli(fmt::format("plan {} -o {}", (d / (std::string(which) + ".yaml")).string(),
                                                    (d / (std::string(which) + ".json")).string()));
    EXPECT_EQ(r.code, 0) << r.output;
    std::ifstream in(d / (std::string(which) + ".json"));
    const auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["status"], "solved") << j["message"];
    EXPECT_EQ(j["scenario"]["map"]["point_cloud"], (d / "pillars.ply").lexically_normal().string());
    EXPECT_GT(j["map"]["points"].size(), 1000u);
    if (std::string(which) == "single") {
      EXPECT_EQ(j["metrics"]["dense_check"], "passed");
      for (const char* b : {"vehicle", "cable", "load"}) EXPECT_GT(j["metrics"]["min_clearance"][b].get<double>(), 0.0) << b;
      // The pillars are in the way: the plan passes close to them, so the map was seen.
      EXPECT_LT(j["metrics"]["min_clearance"]["vehicle"].get<double>(), 1.0);
    } else {
      EXPECT_TRUE(j["metrics"]["check"]["passed"].get<bool>());
      EXPECT_GT(j["metrics"]["check"]["min_clearance_vehicle_m"].get<double>(), 0.0);
    }
  }
}

// An OctoMap written by `slung voxelize` from the warehouse example's primitives, planned on.
TEST(MapPlan, SinglePlanOnAnOctomapPassesTheDenseCheck) {
  const fs::path d = tmpdir();
  const std::string src = SLUNG_SOURCE_DIR;
  auto r = slung::test::run_cli(fmt::format("voxelize {}/examples/warehouse_primitives.yaml -o {} --resolution 0.1", src,
                                            (d / "warehouse.bt").string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(src + "/examples/warehouse_map.yaml");
  std::string sc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  sc.replace(sc.find("octomap: maps/warehouse.bt"), 26, "octomap: warehouse.bt");
  std::ofstream(d / "warehouse.yaml") << sc;
  r = slung::test::run_cli(fmt::format("plan {} -o {}", (d / "warehouse.yaml").string(), (d / "warehouse.json").string()));
  EXPECT_EQ(r.code, 0) << r.output;
  std::ifstream jin(d / "warehouse.json");
  const auto j = nlohmann::json::parse(jin);
  EXPECT_EQ(j["status"], "solved") << j["message"];
  EXPECT_EQ(j["metrics"]["dense_check"], "passed");
  EXPECT_EQ(j["map"]["kind"], "octomap");
  EXPECT_GT(j["map"]["total_points"].get<int>(), 100000);
  EXPECT_LE(j["map"]["points"].size(), 100000u);
  for (const char* b : {"vehicle", "cable", "load"}) EXPECT_GT(j["metrics"]["min_clearance"][b].get<double>(), 0.0) << b;
  EXPECT_LT(j["metrics"]["min_clearance"]["vehicle"].get<double>(), 1.0);  // it passes the pallets
}

TEST(MapPlan, MalformedMapFilesExitTwoNamingKeyAndFile) {
  const fs::path d = tmpdir();
  std::ofstream(d / "broken.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nend_header\n1 2 3\n4 5\n";
  std::string sc = kSingle;
  sc.replace(sc.find("pillars.ply"), 11, "broken.ply");
  std::ofstream(d / "broken.yaml") << sc;
  auto r = slung::test::run_cli(fmt::format("plan {} -o {}", (d / "broken.yaml").string(), (d / "broken.json").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("map.point_cloud"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("broken.ply"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("line 9"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "broken.json"));
  sc = kSingle;
  sc.replace(sc.find("point_cloud: pillars.ply, resolution: 0.05"), 42, "octomap: nothing.bt");
  std::ofstream(d / "missing.yaml") << sc;
  r = slung::test::run_cli(fmt::format("plan {} -o {}", (d / "missing.yaml").string(), (d / "missing.json").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("map.octomap"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nothing.bt: cannot open"), std::string::npos) << r.output;
}

}  // namespace
