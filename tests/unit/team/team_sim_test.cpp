// Team closed loop (seed Sections 4.2.2-4.2.4): cable model, disturbance observer, gust
// rejection, reproducibility, and the team examples flown with the proposed method and the
// formation baseline through the library API (simulate_team). Design: docs/team_control.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <variant>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/io/result_io.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/team/dob.hpp"
#include "slung/team/team_sim.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::team;
using nlohmann::json;

namespace {

using slung::test_support::example;

using slung::test_support::flown;

std::string or_null(const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : "null"; }

void print_rmse(const std::string& what, const Result& r) {
  const auto* m = r.metrics_as<TeamSimMetrics>();
  if (!m) {
    std::printf("%s: %s %s\n", what.c_str(), std::string(to_string(r.status)).c_str(), r.message.c_str());
    return;
  }
  const Vec3 lp = m->rmse.load.position, lv = m->rmse.load.velocity;
  std::printf("%s: %s, slack %lld | load pos [%.3f %.3f %.3f] vel [%.3f %.3f %.3f]\n", what.c_str(),
              std::string(to_string(r.status)).c_str(), m->slack_events, lp.x(), lp.y(), lp.z(), lv.x(), lv.y(), lv.z());
  for (const auto& v : m->rmse.vehicles) {
    const Vec3 p = v.position, w = v.velocity;
    std::printf("   vehicle %d pos [%.3f %.3f %.3f] vel [%.3f %.3f %.3f]\n", v.vehicle + 1, p.x(), p.y(), p.z(), w.x(),
                w.y(), w.z());
  }
  std::printf("   min clearance vehicle %s cable %s load %s, min vehicle distance %.3f m\n",
              or_null(m->min_clearance.vehicle).c_str(), or_null(m->min_clearance.cable).c_str(),
              or_null(m->min_clearance.load).c_str(), m->min_inter_vehicle_distance);
}

// A hover scenario: the team_narrow team at rest at its start, goal = start.
Scenario hover_scenario() {
  Scenario sc = example("team_narrow");
  sc.goal_load = sc.start_load;
  sc.obstacles.clear();
  return sc;
}

// Team truth model at the hover state of `ref` (sample 0), setpoints holding the hover.
TeamTruthModel hover_truth(const Scenario& sc, const Trajectory& ref, CableSpring& cable) {
  const int n = sc.team.count;
  TeamTruthParams tp;
  tp.load_mass = sc.load.mass;
  tp.vehicle_mass.assign(n, sc.vehicle.mass);
  tp.gravity = sc.gravity;
  const double T0 = ref.cables[0].tension[0].norm();
  tp.cable.stiffness = T0 / 1e-3;
  tp.cable.rest_length = sc.cable.length - 1e-3;
  tp.cable.damping = 2.0 * std::sqrt(tp.cable.stiffness * 0.2);
  cable = tp.cable;
  sim::AttitudeControllerParams ac;
  TeamTruthModel truth(tp, ac, sc.simulation, 2000.0);
  std::vector<sim::RigidBodyState> x0(n);
  std::vector<sim::AttitudeSetpoint> sp(n);
  for (int i = 0; i < n; ++i) {
    x0[i].position = ref.vehicles[i].position[0];
    x0[i].attitude = ref.vehicles[i].attitude[0];
    const Vec3 e = sim::zyx_from_quat(x0[i].attitude);
    sp[i] = {ref.vehicles[i].thrust[0], e.x(), e.y(), e.z()};
  }
  truth.reset(ref.load_position[0], Vec3::Zero(), x0, sp);
  return truth;
}

// Largest position error of vehicle i against the reference over samples with t in [t0, t1].
double max_error(const Result& r, int i, double t0, double t1) {
  double e = 0.0;
  for (std::size_t s = 0; s < r.trajectory.size(); ++s)
    if (r.trajectory.t[s] >= t0 && r.trajectory.t[s] <= t1)
      e = std::max(e, (r.trajectory.vehicles[i].position[s] - r.reference->vehicles[i].position[s]).norm());
  return e;
}

}  // namespace

// ---- cable model -----------------------------------------------------------------------------

TEST(TeamCable, UnilateralSpringDamper) {
  const CableSpring c{1.0, 4000.0, 50.0};
  bool taut = false;
  // stretched 1 mm, at rest: k * 1 mm along d
  Vec3 T = cable_force(c, Vec3(0, 0, 1.001), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), &taut);
  EXPECT_TRUE(taut);
  EXPECT_NEAR(T.z(), 4.0, 1e-9);
  EXPECT_NEAR(T.head<2>().norm(), 0.0, 1e-12);
  // stretching rate adds c * rate
  T = cable_force(c, Vec3(0, 0, 1.001), Vec3(0, 0, 0.02), Vec3::Zero(), Vec3::Zero(), &taut);
  EXPECT_NEAR(T.z(), 5.0, 1e-9);
  // closing in fast: damping exceeds the spring -> slack (a cable cannot push)
  T = cable_force(c, Vec3(0, 0, 1.001), Vec3(0, 0, -0.2), Vec3::Zero(), Vec3::Zero(), &taut);
  EXPECT_FALSE(taut);
  EXPECT_EQ(T, Vec3::Zero());
  // shorter than the rest length: slack whatever the rate
  T = cable_force(c, Vec3(0.3, 0, 0.9), Vec3(0.5, 0, 0.5), Vec3::Zero(), Vec3::Zero(), &taut);
  EXPECT_FALSE(taut);
  EXPECT_EQ(T, Vec3::Zero());
}

TEST(TeamCable, TautAtHoverSlackWhenVehiclesCloseIn) {
  const Scenario sc = hover_scenario();
  const Trajectory ref = hover_trajectory(sc, sc.start_load, 0.8, 2.0);
  CableSpring cable;
  TeamTruthModel truth = hover_truth(sc, ref, cable);
  const int n = truth.count();
  std::vector<Vec3> wind(n, Vec3::Zero());
  // hover: every cable stays taut, the load stays put (static stretch 1 mm -> equilibrium at l)
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(truth.step(wind.data()), 0) << "step " << k;
  EXPECT_EQ(truth.slack_events(), 0);
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(truth.taut(i));
    EXPECT_NEAR(truth.cable_force(i).norm(), ref.cables[i].tension[0].norm(), 0.05);
  }
  EXPECT_LT((truth.load_position() - sc.start_load).norm(), 2e-3);
  // the vehicles close in on the load (pushed toward it with 30 N for 10 ms): every cable goes
  // slack (one event each) and the load falls freely
  for (int i = 0; i < n; ++i) wind[i] = -30.0 * (truth.vehicle(i).position - truth.load_position()).normalized();
  for (int k = 0; k < 20; ++k) truth.step(wind.data());
  EXPECT_EQ(truth.slack_events(), n);
  for (int i = 0; i < n; ++i) {
    EXPECT_FALSE(truth.taut(i));
    EXPECT_EQ(truth.cable_force(i), Vec3::Zero());
  }
  const Vec3 v0 = truth.load_velocity();
  truth.step(wind.data());
  EXPECT_NEAR((truth.load_velocity() - v0).z() / truth.dt(), -sc.gravity, 1e-6);
}

// ---- disturbance observer --------------------------------------------------------------------

TEST(TeamDob, ConvergesToAConstantForce) {
  const double m = 0.762, L = 6.0, dt = 0.01;
  DisturbanceObserver dob(m, L);
  const Vec3 d(0.4, -0.3, -3.2);  // e.g. a cable pulling down and sideways
  Vec3 v = Vec3::Zero();
  dob.reset(v);
  for (int k = 1; k <= 200; ++k) {
    const Vec3 u(0.2 * std::sin(0.05 * k), 0.1, 7.0 - m * 9.81 + 0.5 * std::cos(0.03 * k));  // known force
    v += dt * (u + d) / m;  // exact for constant forces over the sample
    dob.update(dt, v, u);
    if (k == static_cast<int>(std::lround(1.0 / (L * dt)))) {  // one time constant: (1 - L dt)^k ~ e^-1
      EXPECT_NEAR((dob.estimate() - d).norm() / d.norm(), std::pow(1.0 - L * dt, k), 1e-9);
    }
  }
  EXPECT_LT((dob.estimate() - d).norm(), 1e-4 * d.norm());
  EXPECT_THROW(DisturbanceObserver(0.0, 1.0), InvalidInput);
}

// ---- formation baseline ----------------------------------------------------------------------

TEST(TeamFormationBaseline, CentroidAboveTheLoadCableLengthStaticTensions) {
  const Scenario sc = hover_scenario();
  Trajectory plan = hover_trajectory(sc, sc.start_load, 0.8, 1.0);
  // a "dynamic" plan: the vehicles lead the load by 0.2 m in x (net horizontal tension)
  for (auto& v : plan.vehicles)
    for (auto& p : v.position) p.x() += 0.2;
  const Trajectory b = formation_static_trajectory(sc, plan);
  ASSERT_EQ(b.size(), plan.size());
  const int n = sc.team.count;
  for (std::size_t s = 0; s < b.size(); s += 10) {
    Vec3 c = Vec3::Zero(), Tsum = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
      const Vec3 d = b.vehicles[i].position[s] - b.load_position[s];
      EXPECT_NEAR(d.norm(), sc.cable.length, 1e-12);            // altitude from the cable length
      EXPECT_LE(d.head<2>().norm(), 0.95 * sc.cable.length + 1e-12);  // within the cable radius
      EXPECT_GT(d.z(), 0.0);
      c += d / n;
      Tsum += b.cables[i].tension[s];
    }
    EXPECT_NEAR(c.head<2>().norm(), 0.0, 1e-12);  // centroid above the load: no dynamics
    EXPECT_NEAR((Tsum - sc.load.mass * sc.gravity * Vec3::UnitZ()).norm(), 0.0, 1e-9);  // static shares
  }
  // thrust/attitude consistent with the vehicle equation: the reference acceleration is ~0 (hover)
  const TeamReference ref = make_team_reference(b, sc.vehicle.mass, sc.gravity);
  for (int i = 0; i < n; ++i) EXPECT_LT(ref.at(i, 0.5).acceleration.norm(), 1e-9);
}

// ---- closed loop -----------------------------------------------------------------------------

TEST(TeamSim, HoverRejectsWindAndAGust) {
  Scenario sc = hover_scenario();
  sc.simulation.wind_mean = {0.5, -0.3, 0.0};  // [N] on every vehicle
  const Trajectory ref = hover_trajectory(sc, sc.start_load, 0.8, 8.0);
  TeamSimSettings st;
  st.default_gust_std = 0.0;
  st.push_vehicle = 0;
  st.push_force = Vec3(1.5, 1.0, 0.0);
  st.push_start = 3.0;
  st.push_duration = 0.5;
  const Result r = fly_team(sc, ref, 3, st);
  ASSERT_EQ(r.status, Status::Reached) << r.message;
  EXPECT_EQ(flown(r).slack_events, 0);
  // steady wind is estimated and compensated: small error before the push and after it
  EXPECT_LT(max_error(r, 0, 2.0, 3.0), 0.02);
  const double peak = max_error(r, 0, 3.0, 4.5);
  std::printf("wind+push: before %.4f m, peak %.4f m, after %.4f m\n", max_error(r, 0, 2.0, 3.0), peak,
              max_error(r, 0, 6.5, 8.0));
  EXPECT_GT(peak, 0.03);   // the push is felt ...
  EXPECT_LT(peak, 0.15);   // ... but stays bounded
  EXPECT_LT(max_error(r, 0, 6.5, 8.0), 0.02);  // and is rejected
  for (int i = 1; i < sc.team.count; ++i) EXPECT_LT(max_error(r, i, 6.5, 8.0), 0.02);
  // without the observer, the constant wind leaves an offset of about F / (m kp)
  st.gains.observer_gain = 0.0;
  const Result p = fly_team(sc, ref, 3, st);
  std::printf("without observer: after %.4f m\n", max_error(p, 1, 6.5, 8.0));
  EXPECT_GT(max_error(p, 1, 6.5, 8.0), 0.08);
}

TEST(TeamSim, ReproduciblePerSeed) {
  const Scenario sc = hover_scenario();
  const Trajectory ref = hover_trajectory(sc, sc.start_load, 0.8, 3.0);
  const Result a = fly_team(sc, ref, 7), b = fly_team(sc, ref, 7), c = fly_team(sc, ref, 8);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t s = 0; s < a.trajectory.size(); ++s) {
    ASSERT_EQ(a.trajectory.load_position[s], b.trajectory.load_position[s]) << s;
    for (int i = 0; i < sc.team.count; ++i) ASSERT_EQ(a.trajectory.vehicles[i].position[s], b.trajectory.vehicles[i].position[s]);
  }
  EXPECT_EQ(io::result_to_json(a)["metrics"].dump(), io::result_to_json(b)["metrics"].dump());
  EXPECT_NE(a.trajectory.load_position.back(), c.trajectory.load_position.back());
}

TEST(TeamSim, OutputShapeAndBadInput) {
  const Scenario sc = hover_scenario();
  const Trajectory ref = hover_trajectory(sc, sc.start_load, 0.8, 1.0);
  const Result r = fly_team(sc, ref, 1);
  EXPECT_EQ(r.system, "team");
  EXPECT_EQ(r.command, "simulate");
  ASSERT_TRUE(r.reference.has_value());
  EXPECT_EQ(r.reference->size(), r.trajectory.size());
  EXPECT_EQ(r.trajectory.vehicles.size(), 3u);
  EXPECT_EQ(r.trajectory.cables.size(), 3u);
  for (std::size_t s = 1; s < r.trajectory.size(); ++s) EXPECT_LE(r.trajectory.t[s] - r.trajectory.t[s - 1], 0.01 + 1e-9);
  const auto* m = r.metrics_as<TeamSimMetrics>();
  ASSERT_TRUE(m);
  EXPECT_EQ(m->rmse.vehicles.size(), 3u);
  EXPECT_GT(m->min_inter_vehicle_distance, 0.0);
  EXPECT_FALSE(m->baseline);  // set by simulate_team
  ASSERT_TRUE(r.extras.safety_ellipsoids);
  const json j = io::result_to_json(r)["metrics"];
  for (const char* key : {"rmse", "load_rmse_axis", "vehicle_rmse_axis", "min_clearance", "min_inter_vehicle_distance",
                          "slack_events", "goal_reached"})
    EXPECT_TRUE(j.contains(key)) << key;
  Scenario bad = sc;
  bad.team.count = 4;
  EXPECT_THROW(fly_team(bad, ref, 1), InvalidInput);
}

TEST(TeamSim, ExplicitZeroDisturbancesMeanOff) {
  Scenario sc = hover_scenario();  // parsed from team_narrow: no gust/mass keys -> defaults
  const Trajectory ref = hover_trajectory(sc, sc.start_load, 0.8, 1.0);
  const TeamSimSettings st;
  const Result d = fly_team(sc, ref, 1, st);
  EXPECT_DOUBLE_EQ(flown(d).disturbances.wind_gust_std_n, st.default_gust_std);
  EXPECT_DOUBLE_EQ(flown(d).disturbances.mass_mismatch, st.default_mass_mismatch);
  // as the reader sets it for `simulation: {wind_gust_std: 0, mass_mismatch: 0}`
  const Scenario zero = io::parse_scenario(
      R"(format: slung-scenario/1
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [0, 0, 1.0]}
world: {bounds: [[-3, -3, 0], [3, 3, 3]]}
simulation: {wind_gust_std: 0, mass_mismatch: 0}
)");
  const Result z = fly_team(zero, hover_trajectory(zero, zero.start_load, 0.8, 1.0), 1, st);
  EXPECT_DOUBLE_EQ(flown(z).disturbances.wind_gust_std_n, 0.0);
  EXPECT_DOUBLE_EQ(flown(z).disturbances.mass_mismatch, 0.0);
  // and 0 flown: without gusts the hover error is sensor noise only (the same scene with the
  // default gusts, over several seeds: one short hover is one realization). The mass mismatch is
  // left out of this comparison: a 3-5 % heavier truth hovers closer in the first second than the
  // nominal one (measured: 6.7 vs 8.0 mm over 8 seeds), a lighter one much worse (22 mm).
  Scenario gusty = zero;
  gusty.simulation.wind_gust_std = st.default_gust_std;
  const Trajectory zref = hover_trajectory(zero, zero.start_load, 0.8, 1.0);
  double with = 0.0, without = 0.0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    with += flown(fly_team(gusty, zref, seed, st)).load_rmse;
    without += flown(fly_team(zero, zref, seed, st)).load_rmse;
  }
  EXPECT_LT(without, with);
}

// ---- team examples: proposed method vs formation baseline (seed Tables 4.5/4.6, Section 4.2.4)

class TeamExamples : public ::testing::TestWithParam<const char*> {};

TEST_P(TeamExamples, ProposedMeetsTargetsAndBeatsTheFormationBaseline) {
  const std::string name = GetParam();
  const Scenario sc = example(name);
  const Result r = simulate_team(sc, 1, false);
  ASSERT_TRUE(r.metrics_as<TeamSimMetrics>()) << name << ": the team planner failed: " << r.message;
  print_rmse(name + " proposed", r);
  EXPECT_EQ(r.status, Status::Reached) << r.message;
  EXPECT_EQ(flown(r).slack_events, 0);
  EXPECT_TRUE(flown(r).goal_reached);
  EXPECT_EQ(flown(r).baseline, "none");
  EXPECT_LE(flown(r).rmse.load.position.maxCoeff(), 0.06);
  for (const auto& v : flown(r).rmse.vehicles) EXPECT_LE(v.position.maxCoeff(), 0.04);
  const Result b = simulate_team(sc, 1, true);
  print_rmse(name + " formation", b);
  ASSERT_TRUE(b.metrics_as<TeamSimMetrics>()) << b.message;
  EXPECT_EQ(flown(b).baseline, "formation");
  const double ratio = flown(b).load_rmse / flown(r).load_rmse;
  std::printf("   load RMSE ratio formation / proposed: %.2f\n", ratio);
  // Issue target: >= 2x (seed 1: narrow ~18x, cluttered ~19x, four ~16x; seeds 1-5 in
  // docs/team_control.md). The baseline's reference ignores the load's equation of motion, so
  // slack cables and even collisions are possible outcomes (seed 4.2.4), not failures of the test.
  EXPECT_GE(ratio, 2.0);
  EXPECT_TRUE(b.status == Status::Reached || b.status == Status::Slack || b.status == Status::Collision);
  EXPECT_TRUE(b.extras.formation_baseline.has_value());
  const auto* bt = b.timing_as<TeamSimTiming>();
  ASSERT_TRUE(bt);
  EXPECT_TRUE(bt->formation_baseline_ms.has_value());
  // the simplified stand-in is still available
  const Result s = simulate_team(sc, 1, TeamBaseline::FormationStatic);
  EXPECT_EQ(flown(s).baseline, "formation_static");
  EXPECT_GT(flown(s).load_rmse, flown(r).load_rmse);
}

INSTANTIATE_TEST_SUITE_P(Team, TeamExamples, ::testing::Values("team_narrow", "team_cluttered", "team_four"));
