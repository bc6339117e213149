// Strict `slung-scenario/1` reader: valid files parse to the right values; every malformed case
// throws slung::InvalidInput whose field() is the expected dotted key and whose what() names the
// file and the key.
#include "slung/io/scenario_io.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>

#include "slung/core/error.hpp"

namespace slung::io {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* const kMinimalSingle = R"(
format: slung-scenario/1
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [6, 0, 1.0]}
)";

const char* const kFullSingle = R"(
format: slung-scenario/1
name: gap
system: single
gravity: 9.8
vehicle:
  mass: 2.5
  radius: 0.4
  height: 0.25
  attitude_response: {a: -8.0, b: 7.5}
  thrust_range: [1.0, 45]
  max_tilt_deg: 30
  inertia: [0.02, 0.03, 0.04]
load: {mass: 0.2, radius: 0.06}
cable: {length: 1.1, radius: 0.12}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [6, 0.5, 1.5]}
obstacles:
  - {shape: ellipsoid, center: [3, 0, 2.6], semi_axes: [0.2, 2.5, 0.3], yaw_deg: 30, name: top}
  - {shape: box, min: [2.5, 1.5, 0], max: [3.5, 2.5, 1], name: crate}
  - {shape: cylinder, center: [4, -2], radius: 0.4, z_range: [0, 3]}
  - {shape: cylinder, center: [1, -2.5], radius: 0.3}
world: {bounds: [[-1, -4, 0], [8, 4, 4]]}
planner:
  horizon: 60
  dt: 0.04
  max_outer_iter: 10
  max_inner_iter: 20
  max_total_iter: 200
  time_budget_s: 0.5
  constraint_tol: 0.002
  inner_tol: 0.001
  penalty_init: 5
  penalty_scale: 4
  penalty_max: 1.0e6
  margin: 0.05
  constraint_substep: 0.02
  minkowski: trace_min
  q_diag: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]
  l_diag: [14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1]
  r_diag: [1, 2, 3]
controller:
  dt: 0.02
  horizon_min: 20
  horizon_max: 40
  k_adaptive: 10
  max_iter: 2
  input_delay: 0.03
  max_line_search: 4
  k_line: 2.5
  stop_tol: 1.0e-5
  q_diag: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
  l_diag: [2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2]
  r_diag: [3, 4, 5]
simulation:
  duration: 12
  truth_rate: 2000
  attitude_rate: 400
  setpoint_delay: 0.01
  replan_rate: 5
  control_rate: 50
  model_planner_delay: false
  planner_latency: 0.03
  noise_position: 0.001
  noise_velocity: 0.02
  noise_attitude: 0.004
  noise_cable_angle: 0.006
  noise_cable_rate: 0.03
  wind_mean: [0.5, -0.2, 0]
  wind_gust_std: 0.3
  wind_gust_tau: 2
  mass_mismatch: 0.05
  seed: 42
  goal_tolerance: 0.1
  goal_speed_tolerance: 0.3
team_planner: {segments: 10, segment_duration: 0.8, samples: 5000, sector_vertices: 6, grid_resolution: 0.2, threads: 2, seed: 7}
)";

const char* const kMinimalTeam = R"(
format: slung-scenario/1
system: team
vehicle: {mass: 1.0, radius: 0.3, height: 0.2}
load: {mass: 0.6, radius: 0.1}
cable: {length: 1.0, radius: 0.05}
start: {load_position: [0, 0, 1]}
goal: {load_position: [5, 0, 1]}
world: {bounds: [[-1, -3, 0], [7, 3, 4]]}
vehicles: {count: 4, min_separation: 0.7}
)";

/// Applies `edit` to the parsed YAML of `base` and returns the re-emitted text.
std::string edited(const char* base, const std::function<void(YAML::Node&)>& edit) {
  YAML::Node root = YAML::Load(base);
  edit(root);
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

// Guard against settings drifting from the reader: mirrors of the settings structs with exactly
// the fields scenario_io.cpp reads and writes. A field added to a settings struct changes its size;
// then add the key to src/io/scenario_io.cpp (parse + scenario_to_json), docs/formats.md and here.
struct PlannerMirror {
  int horizon;
  double dt;
  int max_outer_iter, max_inner_iter, max_total_iter;
  double time_budget_s, constraint_tol, inner_tol, penalty_init, input_penalty_init, penalty_scale, penalty_max, near_active, margin,
      huber_radius, min_tension_ratio, constraint_substep;
  MinkowskiMethod minkowski;
  int stage_culling_from;
  double goal_tolerance, goal_speed_tolerance, max_duration;
  std::array<double, 14> q_diag, l_diag;
  std::array<double, 3> r_diag;
  std::array<double, 14> time_delay_q_diag, time_delay_l_diag;
  std::array<double, 3> time_delay_r_diag;
  double time_delay_jump_weight;
};
struct ControllerMirror {
  double dt;
  int horizon_min, horizon_max;
  double k_adaptive;
  int max_iter;
  double input_delay;
  int max_line_search;
  double k_line, stop_tol, min_tension_ratio;
  std::array<double, 14> q_diag, l_diag;
  std::array<double, 3> r_diag;
  std::array<double, 14> time_delay_q_diag, time_delay_l_diag;
  std::array<double, 3> time_delay_r_diag;
  double time_delay_jump_weight;
};
struct SimulationMirror {
  double duration, truth_rate, attitude_rate, setpoint_delay, replan_rate, control_rate;
  bool model_planner_delay;
  double planner_latency, noise_position, noise_velocity, noise_attitude, noise_cable_angle, noise_cable_rate;
  std::array<double, 3> wind_mean;
  double wind_gust_std, wind_gust_tau, mass_mismatch;
  std::uint64_t seed;
  double goal_tolerance, goal_speed_tolerance, max_slack_duration;
  bool wind_gust_std_given, mass_mismatch_given;
};
struct TeamPlannerMirror {
  int segments;
  double segment_duration;
  int samples, sector_vertices;
  double grid_resolution;
  int threads;
  std::uint64_t seed;
};

TEST(ScenarioIo, ReaderCoversEverySettingsField) {
  EXPECT_EQ(sizeof(PlannerSettings), sizeof(PlannerMirror)) << "PlannerSettings changed: update scenario_io.cpp";
  EXPECT_EQ(sizeof(ControllerSettings), sizeof(ControllerMirror)) << "ControllerSettings changed: update scenario_io.cpp";
  EXPECT_EQ(sizeof(SimulationSettings), sizeof(SimulationMirror)) << "SimulationSettings changed: update scenario_io.cpp";
  EXPECT_EQ(sizeof(TeamPlannerSettings), sizeof(TeamPlannerMirror)) << "TeamPlannerSettings changed: update scenario_io.cpp";
}

TEST(ScenarioIo, MinimalSingleGetsDefaults) {
  const Scenario sc = parse_scenario(kMinimalSingle, "min.yaml");
  EXPECT_EQ(sc.source, "min.yaml");
  EXPECT_EQ(sc.system, SystemKind::Single);
  EXPECT_EQ(sc.name, "");
  EXPECT_DOUBLE_EQ(sc.gravity, 9.81);
  EXPECT_DOUBLE_EQ(sc.vehicle.mass, 2.473);
  EXPECT_DOUBLE_EQ(sc.vehicle.attitude_a, -7.904);
  EXPECT_DOUBLE_EQ(sc.vehicle.attitude_b, 7.979);
  EXPECT_DOUBLE_EQ(sc.vehicle.thrust_min, 0.0);
  EXPECT_DOUBLE_EQ(sc.vehicle.thrust_max, 2.0 * (2.473 + 0.152) * 9.81);
  EXPECT_NEAR(sc.vehicle.max_tilt, 35 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(sc.load.radius, 0.05);
  EXPECT_DOUBLE_EQ(sc.cable.length, 1.2);
  EXPECT_TRUE(sc.start_load.isApprox(Vec3(0, 0, 1)));
  EXPECT_TRUE(sc.goal_load.isApprox(Vec3(6, 0, 1)));
  EXPECT_TRUE(sc.obstacles.empty());
  EXPECT_FALSE(sc.world.has_bounds);
  EXPECT_DOUBLE_EQ(sc.world.floor_z(), 0.0);
  EXPECT_EQ(sc.planner.horizon, PlannerSettings{}.horizon);
  EXPECT_EQ(sc.planner.minkowski, MinkowskiMethod::Directional);
  EXPECT_EQ(sc.simulation.seed, 1u);
}

TEST(ScenarioIo, FullSingleParsesEveryKey) {
  const Scenario sc = parse_scenario(kFullSingle, "full.yaml");
  EXPECT_EQ(sc.name, "gap");
  EXPECT_DOUBLE_EQ(sc.gravity, 9.8);
  EXPECT_DOUBLE_EQ(sc.vehicle.mass, 2.5);
  EXPECT_DOUBLE_EQ(sc.vehicle.radius, 0.4);
  EXPECT_DOUBLE_EQ(sc.vehicle.height, 0.25);
  EXPECT_DOUBLE_EQ(sc.vehicle.attitude_a, -8.0);
  EXPECT_DOUBLE_EQ(sc.vehicle.attitude_b, 7.5);
  EXPECT_DOUBLE_EQ(sc.vehicle.thrust_min, 1.0);
  EXPECT_DOUBLE_EQ(sc.vehicle.thrust_max, 45.0);
  EXPECT_NEAR(sc.vehicle.max_tilt, 30 * kDeg, 1e-15);
  EXPECT_TRUE(sc.vehicle.inertia.isApprox(Vec3(0.02, 0.03, 0.04)));
  EXPECT_DOUBLE_EQ(sc.load.mass, 0.2);
  EXPECT_DOUBLE_EQ(sc.load.radius, 0.06);
  EXPECT_DOUBLE_EQ(sc.cable.length, 1.1);
  EXPECT_DOUBLE_EQ(sc.cable.radius, 0.12);
  EXPECT_TRUE(sc.goal_load.isApprox(Vec3(6, 0.5, 1.5)));

  ASSERT_EQ(sc.obstacles.size(), 4u);
  const Obstacle& e = sc.obstacles[0];
  EXPECT_EQ(e.shape, Obstacle::Shape::Ellipsoid);
  EXPECT_EQ(e.name, "top");
  EXPECT_TRUE(e.center.isApprox(Vec3(3, 0, 2.6)));
  EXPECT_TRUE(e.semi_axes.isApprox(Vec3(0.2, 2.5, 0.3)));
  EXPECT_NEAR(e.yaw, 30 * kDeg, 1e-15);
  const Obstacle& b = sc.obstacles[1];
  EXPECT_EQ(b.shape, Obstacle::Shape::Box);
  EXPECT_EQ(b.name, "crate");
  EXPECT_TRUE(b.min.isApprox(Vec3(2.5, 1.5, 0)));
  EXPECT_TRUE(b.max.isApprox(Vec3(3.5, 2.5, 1)));
  const Obstacle& c = sc.obstacles[2];
  EXPECT_EQ(c.shape, Obstacle::Shape::Cylinder);
  EXPECT_DOUBLE_EQ(c.center.x(), 4);
  EXPECT_DOUBLE_EQ(c.center.y(), -2);
  EXPECT_DOUBLE_EQ(c.radius, 0.4);
  EXPECT_DOUBLE_EQ(c.z_min, 0);
  EXPECT_DOUBLE_EQ(c.z_max, 3);
  const Obstacle& u = sc.obstacles[3];  // no z_range: unbounded
  EXPECT_LE(u.z_min, -1e8);
  EXPECT_GE(u.z_max, 1e8);

  EXPECT_TRUE(sc.world.has_bounds);
  EXPECT_TRUE(sc.world.lower.isApprox(Vec3(-1, -4, 0)));
  EXPECT_TRUE(sc.world.upper.isApprox(Vec3(8, 4, 4)));

  const PlannerSettings& p = sc.planner;
  EXPECT_EQ(p.horizon, 60);
  EXPECT_DOUBLE_EQ(p.dt, 0.04);
  EXPECT_EQ(p.max_outer_iter, 10);
  EXPECT_EQ(p.max_inner_iter, 20);
  EXPECT_EQ(p.max_total_iter, 200);
  EXPECT_DOUBLE_EQ(p.time_budget_s, 0.5);
  EXPECT_DOUBLE_EQ(p.constraint_tol, 0.002);
  EXPECT_DOUBLE_EQ(p.inner_tol, 0.001);
  EXPECT_DOUBLE_EQ(p.penalty_init, 5);
  EXPECT_DOUBLE_EQ(p.penalty_scale, 4);
  EXPECT_DOUBLE_EQ(p.penalty_max, 1e6);
  EXPECT_DOUBLE_EQ(p.margin, 0.05);
  EXPECT_DOUBLE_EQ(p.constraint_substep, 0.02);
  EXPECT_EQ(p.minkowski, MinkowskiMethod::TraceMin);
  EXPECT_DOUBLE_EQ(p.q_diag[13], 14);
  EXPECT_DOUBLE_EQ(p.l_diag[0], 14);
  EXPECT_DOUBLE_EQ(p.r_diag[2], 3);

  const ControllerSettings& k = sc.controller;
  EXPECT_DOUBLE_EQ(k.dt, 0.02);
  EXPECT_EQ(k.horizon_min, 20);
  EXPECT_EQ(k.horizon_max, 40);
  EXPECT_DOUBLE_EQ(k.k_adaptive, 10);
  EXPECT_EQ(k.max_iter, 2);
  EXPECT_DOUBLE_EQ(k.input_delay, 0.03);
  EXPECT_EQ(k.max_line_search, 4);
  EXPECT_DOUBLE_EQ(k.k_line, 2.5);
  EXPECT_DOUBLE_EQ(k.stop_tol, 1e-5);
  EXPECT_DOUBLE_EQ(k.q_diag[5], 1);
  EXPECT_DOUBLE_EQ(k.l_diag[5], 2);
  EXPECT_DOUBLE_EQ(k.r_diag[1], 4);

  const SimulationSettings& m = sc.simulation;
  EXPECT_DOUBLE_EQ(m.duration, 12);
  EXPECT_DOUBLE_EQ(m.truth_rate, 2000);
  EXPECT_DOUBLE_EQ(m.attitude_rate, 400);
  EXPECT_DOUBLE_EQ(m.setpoint_delay, 0.01);
  EXPECT_DOUBLE_EQ(m.replan_rate, 5);
  EXPECT_DOUBLE_EQ(m.control_rate, 50);
  EXPECT_FALSE(m.model_planner_delay);
  EXPECT_DOUBLE_EQ(m.planner_latency, 0.03);
  EXPECT_DOUBLE_EQ(m.noise_position, 0.001);
  EXPECT_DOUBLE_EQ(m.noise_velocity, 0.02);
  EXPECT_DOUBLE_EQ(m.noise_attitude, 0.004);
  EXPECT_DOUBLE_EQ(m.noise_cable_angle, 0.006);
  EXPECT_DOUBLE_EQ(m.noise_cable_rate, 0.03);
  EXPECT_DOUBLE_EQ(m.wind_mean[0], 0.5);
  EXPECT_DOUBLE_EQ(m.wind_mean[1], -0.2);
  EXPECT_DOUBLE_EQ(m.wind_gust_std, 0.3);
  EXPECT_DOUBLE_EQ(m.wind_gust_tau, 2);
  EXPECT_DOUBLE_EQ(m.mass_mismatch, 0.05);
  EXPECT_EQ(m.seed, 42u);
  EXPECT_DOUBLE_EQ(m.goal_tolerance, 0.1);
  EXPECT_DOUBLE_EQ(m.goal_speed_tolerance, 0.3);

  const TeamPlannerSettings& t = sc.team_planner;
  EXPECT_EQ(t.segments, 10);
  EXPECT_DOUBLE_EQ(t.segment_duration, 0.8);
  EXPECT_EQ(t.samples, 5000);
  EXPECT_EQ(t.sector_vertices, 6);
  EXPECT_DOUBLE_EQ(t.grid_resolution, 0.2);
  EXPECT_EQ(t.threads, 2);
  EXPECT_EQ(t.seed, 7u);
}

TEST(ScenarioIo, AttitudeModelKeys) {
  // Default: the first-order model, with the delay's documented default.
  const Scenario fo = parse_scenario(kMinimalSingle, "a.yaml");
  EXPECT_EQ(fo.vehicle.attitude_model, AttitudeModel::FirstOrder);
  EXPECT_EQ(fo.vehicle.attitude_delay, kDefaultAttitudeDelay);
  // time_delay needs neither a nor b; its delay may be given.
  const Scenario td = parse_scenario(edited(kMinimalSingle, [](YAML::Node& r) {
    r["vehicle"]["attitude_model"] = "time_delay";
    r["vehicle"].remove("attitude_response");
  }));
  EXPECT_EQ(td.vehicle.attitude_model, AttitudeModel::TimeDelay);
  EXPECT_FALSE(td.vehicle.attitude_ab_given);
  const Scenario td2 = parse_scenario(edited(kMinimalSingle, [](YAML::Node& r) {
    r["vehicle"]["attitude_model"] = "time_delay";
    r["vehicle"]["attitude_response"] = YAML::Load("{delay: 0.08}");
  }));
  EXPECT_EQ(td2.vehicle.attitude_delay, 0.08);
  // Both round-trip through scenario_to_json.
  for (const Scenario* sc : {&fo, &td2}) {
    const Scenario b = parse_scenario(scenario_to_json(*sc).dump(), "b.json");
    EXPECT_EQ(b.vehicle.attitude_model, sc->vehicle.attitude_model);
    EXPECT_EQ(b.vehicle.attitude_delay, sc->vehicle.attitude_delay);
  }
}

TEST(ScenarioIo, MinimalTeam) {
  const Scenario sc = parse_scenario(kMinimalTeam, "team.yaml");
  EXPECT_EQ(sc.system, SystemKind::Team);
  EXPECT_EQ(sc.team.count, 4);
  EXPECT_DOUBLE_EQ(sc.team.min_separation, 0.7);
  EXPECT_DOUBLE_EQ(sc.vehicle.thrust_max, 2.0 * (1.0 + 0.6 / 4) * 9.81);
  EXPECT_DOUBLE_EQ(sc.vehicle.attitude_a, VehicleParams{}.attitude_a);  // optional for team
  EXPECT_TRUE(sc.world.has_bounds);
  // vehicles: is optional for a team, with the documented defaults.
  const Scenario d = parse_scenario(edited(kMinimalTeam, [](YAML::Node& r) { r.remove("vehicles"); }));
  EXPECT_EQ(d.team.count, TeamParams{}.count);
  EXPECT_DOUBLE_EQ(d.vehicle.thrust_max, 2.0 * (1.0 + 0.6 / 3) * 9.81);
}

TEST(ScenarioIo, DisturbanceKeysGivenTellsExplicitZeroFromAbsent) {
  // The team simulator applies realistic gust/mass-mismatch defaults only where the key is absent.
  const Scenario absent = parse_scenario(kMinimalTeam);
  EXPECT_FALSE(absent.simulation.wind_gust_std_given);
  EXPECT_FALSE(absent.simulation.mass_mismatch_given);
  EXPECT_DOUBLE_EQ(absent.simulation.wind_gust_std, 0.0);
  const Scenario zero = parse_scenario(edited(kMinimalTeam, [](YAML::Node& r) {
    r["simulation"] = YAML::Load("{wind_gust_std: 0, mass_mismatch: 0}");
  }));
  EXPECT_TRUE(zero.simulation.wind_gust_std_given);
  EXPECT_TRUE(zero.simulation.mass_mismatch_given);
  EXPECT_DOUBLE_EQ(zero.simulation.wind_gust_std, 0.0);
  EXPECT_DOUBLE_EQ(zero.simulation.mass_mismatch, 0.0);
  const Scenario one = parse_scenario(edited(kMinimalTeam, [](YAML::Node& r) {
    r["simulation"] = YAML::Load("{mass_mismatch: 0.02}");
  }));
  EXPECT_FALSE(one.simulation.wind_gust_std_given);
  EXPECT_TRUE(one.simulation.mass_mismatch_given);
  EXPECT_DOUBLE_EQ(one.simulation.mass_mismatch, 0.02);
}

TEST(ScenarioIo, TeamDoesNotCheckVehiclePointAboveTheLoad) {
  // An obstacle 1 m above the team's start load blocks a single vehicle but not a team (the team
  // planner places the vehicles), so only the single system rejects it.
  auto add_ceiling_box = [](YAML::Node& r) {
    r["obstacles"].push_back(YAML::Load("{shape: box, min: [-0.5, -0.5, 1.9], max: [0.5, 0.5, 2.1]}"));
  };
  EXPECT_NO_THROW(parse_scenario(edited(kMinimalTeam, add_ceiling_box)));
  try {
    parse_scenario(edited(kMinimalSingle, add_ceiling_box));
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "start.load_position");
  }
}

TEST(ScenarioIo, EmptyOrNullObstacleListIsValid) {
  EXPECT_TRUE(parse_scenario(std::string(kMinimalSingle) + "obstacles: []\n").obstacles.empty());
  EXPECT_TRUE(parse_scenario(std::string(kMinimalSingle) + "obstacles:\n").obstacles.empty());
}

TEST(ScenarioIo, JsonIsNormalizedAndParsesBackToTheSameScenario) {
  for (const char* text : {kMinimalSingle, kFullSingle, kMinimalTeam}) {
    const Scenario a = parse_scenario(text, "a.yaml");
    const nlohmann::json j = scenario_to_json(a);
    EXPECT_EQ(j["format"], "slung-scenario/1");
    for (const char* key : {"name", "system", "gravity", "vehicle", "load", "cable", "start", "goal", "obstacles",
                            "planner", "controller", "simulation", "team_planner"})
      EXPECT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j["vehicle"].contains("thrust_range"));
    EXPECT_EQ(j["planner"].size(), 29u);     // every PlannerSettings field
    EXPECT_EQ(j["controller"].size(), 17u);  // every ControllerSettings field
    EXPECT_EQ(j["simulation"].size(), 21u);  // every SimulationSettings field
    EXPECT_EQ(j["team_planner"].size(), 7u);
    // JSON is YAML: the strict reader accepts the normalized form and gets the same values.
    const Scenario b = parse_scenario(j.dump(), "b.json");
    EXPECT_EQ(scenario_to_json(b), j);
    EXPECT_NEAR(b.vehicle.max_tilt, a.vehicle.max_tilt, 1e-14);
    EXPECT_DOUBLE_EQ(b.vehicle.thrust_max, a.vehicle.thrust_max);
    ASSERT_EQ(b.obstacles.size(), a.obstacles.size());
  }
  const nlohmann::json full = scenario_to_json(parse_scenario(kFullSingle));
  EXPECT_EQ(full["obstacles"][2]["z_range"], nlohmann::json::array({0.0, 3.0}));
  EXPECT_FALSE(full["obstacles"][3].contains("z_range"));  // unbounded stays unbounded
  EXPECT_NEAR(full["obstacles"][0]["yaw_deg"].get<double>(), 30.0, 1e-12);
  EXPECT_EQ(full["world"]["bounds"][0], nlohmann::json::array({-1.0, -4.0, 0.0}));
  EXPECT_FALSE(scenario_to_json(parse_scenario(kMinimalSingle)).contains("vehicles"));
  EXPECT_EQ(scenario_to_json(parse_scenario(kMinimalTeam))["vehicles"]["count"], 4);
}

TEST(ScenarioIo, LoadScenarioFromFileNamesTheFileInErrors) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/slung_scenario_io_test.yaml";
  {
    std::ofstream(path) << kMinimalSingle;
  }
  EXPECT_DOUBLE_EQ(load_scenario(path).vehicle.mass, 2.473);
  EXPECT_EQ(load_scenario(path).source, path);
  {
    std::ofstream(path) << edited(kMinimalSingle, [](YAML::Node& r) { r["load"]["mass"] = -1; });
  }
  try {
    load_scenario(path);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "load.mass");
    EXPECT_EQ(std::string(e.what()).rfind(path + ": load.mass: ", 0), 0u) << e.what();
  }
  std::remove(path.c_str());
}

#ifdef SLUNG_SOURCE_DIR
TEST(ScenarioIo, ShippedExamplesAreValid) {
  const std::filesystem::path dir = std::filesystem::path(SLUNG_SOURCE_DIR) / "examples";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no examples folder";
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW({
      try {
        const Scenario sc = load_scenario(entry.path().string());
        EXPECT_EQ(parse_scenario(scenario_to_json(sc).dump()).obstacles.size(), sc.obstacles.size());
      } catch (const InvalidInput& e) {
        ADD_FAILURE() << e.what();
        throw;
      }
    }) << entry.path();
  }
}
#endif

TEST(ScenarioIo, MissingFile) {
  const std::string path = ::testing::TempDir() + "/definitely/not/here.yaml";
  try {
    load_scenario(path);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "");
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, YamlSyntaxErrorReportsLineAndColumn) {
  const std::string text = "format: slung-scenario/1\nsystem: single\nvehicle: {mass: 2, radius: [1\n";
  try {
    parse_scenario(text, "broken.yaml");
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "");
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("broken.yaml: YAML syntax error at line ", 0), 0u) << what;
    EXPECT_NE(what.find("column"), std::string::npos) << what;
  }
}

TEST(ScenarioIo, EmptyDocument) {
  EXPECT_THROW(parse_scenario("", "empty.yaml"), InvalidInput);
  EXPECT_THROW(parse_scenario("- 1\n- 2\n", "list.yaml"), InvalidInput);
}

// A second YAML document is an error, not ignored (valid or broken).
TEST(ScenarioIo, SecondDocumentIsRejected) {
  std::string one = kMinimalSingle;
  if (one.back() != '\n') one += '\n';
  EXPECT_NO_THROW(parse_scenario(one, "one.yaml"));
  try {
    parse_scenario(one + "---\nname: other\n", "two.yaml");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("more than one YAML document"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("two.yaml"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_scenario(one + "---\nfoo: [1\n", "broken.yaml"), InvalidInput);
  EXPECT_THROW(parse_scenario(one + "...\nname: x\n", "ended.yaml"), InvalidInput);
  EXPECT_THROW(parse_scenario(one + "--- {name: x}\n", "inline.yaml"), InvalidInput);
  // markers that open the only document, trailing markers, comments and directives are fine
  EXPECT_NO_THROW(parse_scenario("%YAML 1.2\n---\n" + one + "...\n# done\n", "marked.yaml"));
  EXPECT_NO_THROW(parse_scenario("# c\n---\n" + one + "---\n", "trailing.yaml"));
}

// yaml-cpp 0.7's LoadAll loops forever on a lone "," (found by fuzz/scenario_fuzz.cpp): the
// reader answers InvalidInput at once.
TEST(ScenarioIo, BrokenStreamsDoNotHang) {
  for (const char* text : {",", "\n,\n", "a: 1\n--- ,", "- !+(.,.)", "[:", "{:"})
    EXPECT_THROW(parse_scenario(text, "hang.yaml"), InvalidInput) << text;
}

TEST(ScenarioIo, QuotedNumberIsAString) {
  const std::string text = std::string(kMinimalSingle) + "gravity: \"9.81\"\n";
  try {
    parse_scenario(text, "q.yaml");
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "gravity");
  }
}

TEST(ScenarioIo, DuplicateKeyIsRejected) {
  const std::string text = std::string(kMinimalSingle) + "gravity: 9.81\ngravity: 9.7\n";
  EXPECT_THROW(parse_scenario(text, "dup.yaml"), InvalidInput);
}

// ---- One case per malformed input -------------------------------------------------------------

struct BadCase {
  std::string name;
  const char* base;
  std::function<void(YAML::Node&)> edit;
  std::string field;
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

YAML::Node yaml(const char* text) { return YAML::Load(text); }

std::vector<BadCase> bad_cases() {
  const char* S = kMinimalSingle;
  const char* T = kMinimalTeam;
  const char* F = kFullSingle;
  auto add_obstacle = [](const char* text) {
    return [text](YAML::Node& r) { r["obstacles"].push_back(YAML::Load(text)); };
  };
  return {
      // Unknown keys, at every depth.
      {"UnknownRootKey", S, [](YAML::Node& r) { r["colour"] = "red"; }, "colour"},
      {"UnknownVehicleKey", S, [](YAML::Node& r) { r["vehicle"]["mas"] = 2; }, "vehicle.mas"},
      {"UnknownAttitudeKey", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"]["c"] = 1; },
       "vehicle.attitude_response.c"},
      {"UnknownLoadKey", S, [](YAML::Node& r) { r["load"]["colour"] = 1; }, "load.colour"},
      {"UnknownStartKey", S, [](YAML::Node& r) { r["start"]["vehicle_position"] = yaml("[0, 0, 2]"); },
       "start.vehicle_position"},
      {"UnknownObstacleKey", S, add_obstacle("{shape: ellipsoid, center: [3, 3, 1], semi_axes: [1, 1, 1], radius: 1}"),
       "obstacles[0].radius"},
      {"BoxKeyOnCylinder", S, add_obstacle("{shape: cylinder, center: [3, 3], radius: 1, min: [0, 0, 0]}"),
       "obstacles[0].min"},
      {"UnknownPlannerKey", S, [](YAML::Node& r) { r["planner"]["horizn"] = 10; }, "planner.horizn"},
      {"UnknownControllerKey", S, [](YAML::Node& r) { r["controller"]["gain"] = 1; }, "controller.gain"},
      {"UnknownSimulationKey", S, [](YAML::Node& r) { r["simulation"]["wind"] = 1; }, "simulation.wind"},
      {"UnknownTeamPlannerKey", T, [](YAML::Node& r) { r["team_planner"]["sample"] = 1; }, "team_planner.sample"},
      {"UnknownWorldKey", S, [](YAML::Node& r) { r["world"]["floor"] = 0; }, "world.floor"},
      {"UnknownVehiclesKey", T, [](YAML::Node& r) { r["vehicles"]["spacing"] = 1; }, "vehicles.spacing"},
      // Wrong types.
      {"StringForNumber", S, [](YAML::Node& r) { r["vehicle"]["mass"] = "heavy"; }, "vehicle.mass"},
      {"BoolForNumber", S, [](YAML::Node& r) { r["cable"]["length"] = true; }, "cable.length"},
      {"ListForNumber", S, [](YAML::Node& r) { r["load"]["mass"] = yaml("[1, 2]"); }, "load.mass"},
      {"ScalarForList", S, [](YAML::Node& r) { r["start"]["load_position"] = 3; }, "start.load_position"},
      {"ShortList", S, [](YAML::Node& r) { r["goal"]["load_position"] = yaml("[1, 2]"); }, "goal.load_position"},
      {"LongList", S, [](YAML::Node& r) { r["goal"]["load_position"] = yaml("[1, 2, 3, 4]"); }, "goal.load_position"},
      {"StringInList", S, [](YAML::Node& r) { r["goal"]["load_position"] = yaml("[1, x, 3]"); }, "goal.load_position"},
      {"ScalarForSection", S, [](YAML::Node& r) { r["vehicle"] = 3; }, "vehicle"},
      {"FloatForInteger", S, [](YAML::Node& r) { r["planner"]["horizon"] = 80.5; }, "planner.horizon"},
      {"NumberForBool", S, [](YAML::Node& r) { r["simulation"]["model_planner_delay"] = 1; },
       "simulation.model_planner_delay"},
      {"ObstaclesNotAList", S, [](YAML::Node& r) { r["obstacles"] = yaml("{shape: box}"); }, "obstacles"},
      {"ObstacleNotAMapping", S, [](YAML::Node& r) { r["obstacles"] = yaml("[3]"); }, "obstacles[0]"},
      {"Q14Wrong", S, [](YAML::Node& r) { r["planner"]["q_diag"] = yaml("[1, 2, 3]"); }, "planner.q_diag"},
      {"WindMeanWrong", S, [](YAML::Node& r) { r["simulation"]["wind_mean"] = yaml("[1, 2]"); }, "simulation.wind_mean"},
      {"NameNotScalar", S, [](YAML::Node& r) { r["name"] = yaml("[a]"); }, "name"},
      // Non-finite values.
      {"NaN", S, [](YAML::Node& r) { r["vehicle"]["mass"] = yaml(".nan"); }, "vehicle.mass"},
      {"Inf", S, [](YAML::Node& r) { r["cable"]["length"] = yaml(".inf"); }, "cable.length"},
      {"NegInfInList", S, [](YAML::Node& r) { r["start"]["load_position"] = yaml("[0, -.inf, 1]"); },
       "start.load_position"},
      // Missing required sections and keys.
      {"MissingFormat", S, [](YAML::Node& r) { r.remove("format"); }, "format"},
      {"MissingSystem", S, [](YAML::Node& r) { r.remove("system"); }, "system"},
      {"MissingVehicle", S, [](YAML::Node& r) { r.remove("vehicle"); }, "vehicle"},
      {"MissingLoad", S, [](YAML::Node& r) { r.remove("load"); }, "load"},
      {"MissingCable", S, [](YAML::Node& r) { r.remove("cable"); }, "cable"},
      {"MissingStart", S, [](YAML::Node& r) { r.remove("start"); }, "start"},
      {"MissingGoal", S, [](YAML::Node& r) { r.remove("goal"); }, "goal"},
      {"MissingVehicleMass", S, [](YAML::Node& r) { r["vehicle"].remove("mass"); }, "vehicle.mass"},
      {"MissingVehicleHeight", S, [](YAML::Node& r) { r["vehicle"].remove("height"); }, "vehicle.height"},
      {"MissingCableRadius", S, [](YAML::Node& r) { r["cable"].remove("radius"); }, "cable.radius"},
      {"MissingLoadPosition", S, [](YAML::Node& r) { r["goal"].remove("load_position"); }, "goal.load_position"},
      {"MissingAttitudeForSingle", S, [](YAML::Node& r) { r["vehicle"].remove("attitude_response"); },
       "vehicle.attitude_response"},
      {"MissingAttitudeB", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"].remove("b"); },
       "vehicle.attitude_response.b"},
      {"UnknownAttitudeModel", S, [](YAML::Node& r) { r["vehicle"]["attitude_model"] = "second_order"; },
       "vehicle.attitude_model"},
      {"TimeDelayWithOnlyA", S,
       [](YAML::Node& r) {
         r["vehicle"]["attitude_model"] = "time_delay";
         r["vehicle"]["attitude_response"].remove("b");
       },
       "vehicle.attitude_response.b"},
      {"NonPositiveDelay", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"]["delay"] = 0; },
       "vehicle.attitude_response.delay"},
      {"DelayTooLong", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"]["delay"] = 2.5; },
       "vehicle.attitude_response.delay"},
      // Found by the property harness: a 1e-12 s delay made RK4 blow up on the Pade pole.
      {"DelayBelowTheStep", S,
       [](YAML::Node& r) {
         r["vehicle"]["attitude_model"] = "time_delay";
         r["vehicle"]["attitude_response"]["delay"] = 0.03;
       },
       "vehicle.attitude_response.delay"},
      {"TimeDelayForTeam", T, [](YAML::Node& r) { r["vehicle"]["attitude_model"] = "time_delay"; },
       "vehicle.attitude_model"},
      {"MissingShape", S, add_obstacle("{center: [3, 3, 1], semi_axes: [1, 1, 1]}"), "obstacles[0].shape"},
      {"MissingSemiAxes", S, add_obstacle("{shape: ellipsoid, center: [3, 3, 1]}"), "obstacles[0].semi_axes"},
      {"MissingBoxMax", S, add_obstacle("{shape: box, min: [3, 3, 1]}"), "obstacles[0].max"},
      {"MissingCylinderRadius", S, add_obstacle("{shape: cylinder, center: [3, 3]}"), "obstacles[0].radius"},
      {"MissingWorldBounds", S, [](YAML::Node& r) { r["world"] = yaml("{}"); }, "world.bounds"},
      // Wrong format, unknown enumerations.
      {"WrongFormat", S, [](YAML::Node& r) { r["format"] = "slung-scenario/2"; }, "format"},
      {"OtherFormat", S, [](YAML::Node& r) { r["format"] = "slung-result/1"; }, "format"},
      {"UnknownSystem", S, [](YAML::Node& r) { r["system"] = "swarm"; }, "system"},
      {"UnknownShape", S, add_obstacle("{shape: sphere, center: [3, 3, 1], radius: 1}"), "obstacles[0].shape"},
      {"UnknownMinkowski", S, [](YAML::Node& r) { r["planner"]["minkowski"] = "exact"; }, "planner.minkowski"},
      // Non-positive physical quantities.
      {"ZeroVehicleMass", S, [](YAML::Node& r) { r["vehicle"]["mass"] = 0; }, "vehicle.mass"},
      {"NegativeLoadMass", S, [](YAML::Node& r) { r["load"]["mass"] = -0.1; }, "load.mass"},
      {"ZeroCableLength", S, [](YAML::Node& r) { r["cable"]["length"] = 0; }, "cable.length"},
      {"NegativeVehicleRadius", S, [](YAML::Node& r) { r["vehicle"]["radius"] = -0.35; }, "vehicle.radius"},
      {"ZeroVehicleHeight", S, [](YAML::Node& r) { r["vehicle"]["height"] = 0; }, "vehicle.height"},
      {"ZeroLoadRadius", S, [](YAML::Node& r) { r["load"]["radius"] = 0; }, "load.radius"},
      {"NegativeCableRadius", S, [](YAML::Node& r) { r["cable"]["radius"] = -1; }, "cable.radius"},
      {"ZeroGravity", S, [](YAML::Node& r) { r["gravity"] = 0; }, "gravity"},
      {"NegativeInertia", S, [](YAML::Node& r) { r["vehicle"]["inertia"] = yaml("[0.03, -0.03, 0.05]"); },
       "vehicle.inertia"},
      {"ZeroSemiAxis", S, add_obstacle("{shape: ellipsoid, center: [3, 3, 1], semi_axes: [1, 0, 1]}"),
       "obstacles[0].semi_axes"},
      {"ZeroCylinderRadius", S, add_obstacle("{shape: cylinder, center: [3, 3], radius: 0}"), "obstacles[0].radius"},
      {"BoxMinNotBelowMax", S, add_obstacle("{shape: box, min: [3, 3, 1], max: [4, 3, 2]}"), "obstacles[0].max"},
      {"ZRangeInverted", S, add_obstacle("{shape: cylinder, center: [3, 3], radius: 0.5, z_range: [2, 2]}"),
       "obstacles[0].z_range"},
      // Vehicle limits.
      {"ThrustMinNegative", S, [](YAML::Node& r) { r["vehicle"]["thrust_range"] = yaml("[-1, 50]"); },
       "vehicle.thrust_range"},
      {"ThrustMinNotBelowMax", S, [](YAML::Node& r) { r["vehicle"]["thrust_range"] = yaml("[50, 50]"); },
       "vehicle.thrust_range"},
      {"TiltZero", S, [](YAML::Node& r) { r["vehicle"]["max_tilt_deg"] = 0; }, "vehicle.max_tilt_deg"},
      {"TiltNinety", S, [](YAML::Node& r) { r["vehicle"]["max_tilt_deg"] = 90; }, "vehicle.max_tilt_deg"},
      {"UnstableAttitude", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"]["a"] = 0; },
       "vehicle.attitude_response.a"},
      {"NonPositiveAttitudeGain", S, [](YAML::Node& r) { r["vehicle"]["attitude_response"]["b"] = -1; },
       "vehicle.attitude_response.b"},
      // Settings out of range.
      {"HorizonTooShort", S, [](YAML::Node& r) { r["planner"]["horizon"] = 1; }, "planner.horizon"},
      {"PlannerDtZero", S, [](YAML::Node& r) { r["planner"]["dt"] = 0; }, "planner.dt"},
      {"SubstepAboveDt", S, [](YAML::Node& r) { r["planner"]["constraint_substep"] = 0.1; },
       "planner.constraint_substep"},
      {"PenaltyScaleOne", S, [](YAML::Node& r) { r["planner"]["penalty_scale"] = 1; }, "planner.penalty_scale"},
      {"NegativeQ", F, [](YAML::Node& r) { r["planner"]["q_diag"][3] = -1; }, "planner.q_diag"},
      {"ZeroR", S, [](YAML::Node& r) { r["controller"]["r_diag"] = yaml("[1, 0, 1]"); }, "controller.r_diag"},
      {"ControllerDtNegative", S, [](YAML::Node& r) { r["controller"]["dt"] = -0.01; }, "controller.dt"},
      {"HorizonMaxBelowMin", S,
       [](YAML::Node& r) {
         r["controller"]["horizon_min"] = 20;
         r["controller"]["horizon_max"] = 19;
       },
       "controller.horizon_max"},
      {"NegativeInputDelay", S, [](YAML::Node& r) { r["controller"]["input_delay"] = -0.01; }, "controller.input_delay"},
      {"ReplanRateZero", S, [](YAML::Node& r) { r["simulation"]["replan_rate"] = 0; }, "simulation.replan_rate"},
      {"AttitudeRateTooLow", S, [](YAML::Node& r) { r["simulation"]["attitude_rate"] = 200; },
       "simulation.attitude_rate"},
      {"AttitudeRateAboveTruth", S, [](YAML::Node& r) { r["simulation"]["attitude_rate"] = 1500; },
       "simulation.attitude_rate"},
      {"NegativeNoise", S, [](YAML::Node& r) { r["simulation"]["noise_position"] = -0.001; },
       "simulation.noise_position"},
      {"DurationZero", S, [](YAML::Node& r) { r["simulation"]["duration"] = 0; }, "simulation.duration"},
      {"NegativeSeed", S, [](YAML::Node& r) { r["simulation"]["seed"] = -1; }, "simulation.seed"},
      {"SamplesZero", S, [](YAML::Node& r) { r["team_planner"]["samples"] = 0; }, "team_planner.samples"},
      {"SegmentsZero", T, [](YAML::Node& r) { r["team_planner"]["segments"] = 0; }, "team_planner.segments"},
      {"NegativeThreads", T, [](YAML::Node& r) { r["team_planner"]["threads"] = -2; }, "team_planner.threads"},
      // Start / goal placement.
      {"StartLoadInsideEllipsoid", S, add_obstacle("{shape: ellipsoid, center: [0, 0, 1], semi_axes: [0.5, 0.5, 0.5], name: blob}"),
       "start.load_position"},
      {"GoalLoadInsideCylinder", S, add_obstacle("{shape: cylinder, center: [6, 0], radius: 0.3}"), "goal.load_position"},
      {"GoalLoadTouchesBox", S, add_obstacle("{shape: box, min: [6.03, -1, 0], max: [7, 1, 3]}"), "goal.load_position"},
      {"StartVehicleInsideBox", S, add_obstacle("{shape: box, min: [-0.5, -0.5, 2.0], max: [0.5, 0.5, 3]}"),
       "start.load_position"},
      {"StartCableThroughBox", S,
       add_obstacle("{shape: box, min: [-0.5, -0.5, 1.55], max: [0.5, 0.5, 1.65]}"),  // load and vehicle clear
       "start.load_position"},
      {"StartBelowFloor", S, [](YAML::Node& r) { r["start"]["load_position"] = yaml("[0, 0, 0.04]"); },
       "start.load_position"},
      {"StartBelowRaisedFloor", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[[-1, -3, 1.0], [8, 3, 4]]"); },
       "start.load_position"},
      {"GoalOutsideBounds", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[[-1, -3, 0], [5, 3, 4]]"); },
       "goal.load_position"},
      {"VehicleAboveCeiling", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[[-1, -3, 0], [8, 3, 2]]"); },
       "start.load_position"},
      {"TeamStartInsideObstacle", T, add_obstacle("{shape: box, min: [-0.5, -0.5, 0], max: [0.5, 0.5, 1.5]}"),
       "start.load_position"},
      {"TeamGoalOutsideBounds", T, [](YAML::Node& r) { r["goal"]["load_position"] = yaml("[5, 0, 4.5]"); },
       "goal.load_position"},
      // World bounds.
      {"BoundsInverted", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[[-1, 3, 0], [8, -3, 4]]"); },
       "world.bounds"},
      {"BoundsOneCorner", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[[-1, -3, 0]]"); }, "world.bounds"},
      {"BoundsFlat", S, [](YAML::Node& r) { r["world"]["bounds"] = yaml("[-1, -3, 0, 8, 3, 4]"); }, "world.bounds"},
      // Team keys.
      {"VehiclesForSingle", S, [](YAML::Node& r) { r["vehicles"] = yaml("{count: 3}"); }, "vehicles"},
      {"TeamWithoutWorld", T, [](YAML::Node& r) { r.remove("world"); }, "world"},
      {"TeamCountOne", T, [](YAML::Node& r) { r["vehicles"]["count"] = 1; }, "vehicles.count"},
      {"TeamCountFloat", T, [](YAML::Node& r) { r["vehicles"]["count"] = 2.5; }, "vehicles.count"},
      {"TeamSeparationZero", T, [](YAML::Node& r) { r["vehicles"]["min_separation"] = 0; }, "vehicles.min_separation"},
      {"TeamAttitudeStillChecked", T, [](YAML::Node& r) { r["vehicle"]["attitude_response"] = yaml("{a: 1, b: 1}"); },
       "vehicle.attitude_response.a"},
      // The full scenario with one bad value deep inside.
      {"FullBadSecondObstacle", F, [](YAML::Node& r) { r["obstacles"][1]["min"][2] = 5; }, "obstacles[1].max"},
      {"FullBadTeamPlanner", F, [](YAML::Node& r) { r["team_planner"]["sector_vertices"] = 2; },
       "team_planner.sector_vertices"},
  };
}

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, ThrowsInvalidInputNamingTheField) {
  const BadCase& c = GetParam();
  const std::string text = edited(c.base, c.edit);
  try {
    parse_scenario(text, "bad.yaml");
    FAIL() << "expected InvalidInput for field " << c.field << "\n" << text;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), c.field) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("bad.yaml: " + c.field + ": ", 0), 0u) << what;
    EXPECT_GT(what.size(), ("bad.yaml: " + c.field + ": ").size()) << "empty reason";
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadScenario, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(ScenarioIo, ObstacleCollisionMessageNamesTheObstacle) {
  const std::string text = edited(kMinimalSingle, [](YAML::Node& r) {
    r["obstacles"].push_back(YAML::Load("{shape: box, min: [10, 10, 0], max: [11, 11, 1]}"));
    r["obstacles"].push_back(YAML::Load("{shape: ellipsoid, center: [6, 0, 1], semi_axes: [0.5, 0.5, 0.5], name: blob}"));
  });
  try {
    parse_scenario(text, "n.yaml");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "goal.load_position");
    EXPECT_NE(std::string(e.what()).find("obstacles[1] 'blob'"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, ClearanceThresholdIsTheRadius) {
  // A box face `gap` metres beside the goal load. For a single vehicle the vertical cable segment
  // starts at the load centre, so its radius (0.1 m) binds; for a team only the load sphere is
  // checked (team load radius 0.1 m here as well, but through the load check).
  auto with_box_at = [](const char* base, double goal_x, double gap) {
    return edited(base, [goal_x, gap](YAML::Node& r) {
      YAML::Node b = YAML::Load("{shape: box, min: [0, -1, 0], max: [1, 1, 1.5]}");
      b["min"][0] = goal_x + gap;
      b["max"][0] = goal_x + gap + 1;
      r["obstacles"].push_back(b);
    });
  };
  EXPECT_NO_THROW(parse_scenario(with_box_at(kMinimalSingle, 6, 0.101)));
  EXPECT_THROW(parse_scenario(with_box_at(kMinimalSingle, 6, 0.099)), InvalidInput);
  EXPECT_NO_THROW(parse_scenario(with_box_at(kMinimalTeam, 5, 0.101)));
  EXPECT_THROW(parse_scenario(with_box_at(kMinimalTeam, 5, 0.099)), InvalidInput);
}

}  // namespace
// Strings are UTF-8 (results are JSON): invalid bytes are refused by the reader, naming the key.
TEST(ScenarioIo, InvalidUtf8InANameIsRejected) {
  std::string base = kMinimalSingle;
  if (base.back() != '\n') base += '\n';
  EXPECT_EQ(parse_scenario(base + "name: \"gr\xC3\xBC\xC3\x9F" "e \xE2\x9C\x93\"\n", "ok.yaml").name, "gr\xC3\xBC\xC3\x9F" "e \xE2\x9C\x93");
  for (const char* bad : {"\xFF", "\xC0\xAF", "\xED\xA0\x80", "\xE2\x9C", "\xF4\x90\x80\x80"}) {
    try {
      parse_scenario(base + "name: \"a" + std::string(bad) + "b\"\n", "bad.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), "name");
      EXPECT_NE(std::string(e.what()).find("UTF-8"), std::string::npos) << e.what();
    }
  }
}

// Finite ranges that rule out hangs, crashes and non-finite results (#12): each value is an exit-2
// error naming its key.
TEST(ScenarioIo, HugeAndTinyValuesAreRejectedNamingTheKey) {
  struct Case {
    const char* yaml_extra;
    const char* key;
  } cases[] = {
      {"planner: {horizon: 100000}\n", "planner.horizon"},
      {"planner: {near_active: 1e6}\n", "planner.near_active"},
      {"planner: {margin: 100}\n", "planner.margin"},
      {"controller: {dt: 1e6}\n", "controller.dt"},
      {"team_planner: {sector_vertices: 100000}\n", "team_planner.sector_vertices"},
      {"team_planner: {samples: 2147483647}\n", "team_planner.samples"},
      {"gravity: 1e12\n", "gravity"},
  };
  for (const auto& c : cases) {
    try {
      parse_scenario(std::string(kMinimalSingle) + c.yaml_extra, "x.yaml");
      ADD_FAILURE() << c.yaml_extra << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), c.key) << e.what();
    }
  }
  // A coordinate near 1e308 and a denormal cable length.
  const std::string base(kMinimalSingle);
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return t;
  };
  EXPECT_THROW(parse_scenario(with("load_position: [0, 0, 1.0]", "load_position: [1e308, 0, 1.0]")), InvalidInput);
  try {
    parse_scenario(with("length: 1.2", "length: 1e-310"));
    ADD_FAILURE() << "denormal cable length accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "cable.length") << e.what();
  }
  try {
    parse_scenario(with("length: 1.2", "length: 1000"));
    ADD_FAILURE() << "1 km cable accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "cable.length") << e.what();
  }
}

}  // namespace slung::io
