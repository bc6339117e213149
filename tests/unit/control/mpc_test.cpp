#include "slung/control/mpc.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "slung/control/reference.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/planner.hpp"
#include "slung/plan/safety.hpp"
#include "slung/sim/attitude_controller.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/sim/truth_model.hpp"
#include "support/test_support.hpp"

// Counting global allocator: every heap allocation in this process goes through here (malloc and
// free underneath, which GCC's new/delete pairing check cannot see through).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t al) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t al) { return operator new(n, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace slung;
using model::Idx;

namespace {
Scenario budgeted_example(const char* name) {
  Scenario sc = test_support::example(name);
  sc.planner.time_budget_s = 10.0;
  return sc;
}
}  // namespace

// Both models' MPCs (the same generic code with each model's limits and nominal input).
template <class M>
class MpcOfEveryModel : public ::testing::Test {};
using Models = ::testing::Types<model::SlungFirstOrder, model::SlungTimeDelay>;
TYPED_TEST_SUITE(MpcOfEveryModel, Models);

TYPED_TEST(MpcOfEveryModel, StepAllocatesNoHeapMemory) {
  using M = TypeParam;
  Scenario sc = budgeted_example("gap.yaml");
  if (std::is_same_v<M, model::SlungTimeDelay>) sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
  plan::BasicPlanner<M> planner(sc);
  const plan::Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  const control::Reference ref = control::make_reference(planner.model(), p, 0.01);
  control::BasicMpc<M> mpc(sc);
  mpc.set_reference(&ref);
  model::State x = ref.x.front();
  mpc.step(0.0, x);  // first (nominal-controller) solve
  long worst = 0;
  for (int i = 1; i < 200; ++i) {
    model::State xs;
    model::Input us;
    ref.sample(0.01 * i, xs, us);
    xs(Idx::xL) += 0.01 * std::sin(i);
    const long before = g_allocations.load();
    const model::Input u = mpc.step(0.01 * i, xs);
    worst = std::max(worst, g_allocations.load() - before);
    ASSERT_TRUE(u.allFinite());
  }
  EXPECT_EQ(worst, 0) << "heap allocations inside Mpc::step";
  // The counter works (sanity check that the test can fail).
  // (A direct call of operator new, which unlike a new-expression cannot be elided.)
  const long before = g_allocations.load();
  void* v = ::operator new(800);
  ::operator delete(v);
  EXPECT_GE(g_allocations.load() - before, 1);
}

// The planner's cost with culling per stage (docs/maps.md) evaluates and expands its stages
// without heap allocations: the candidate lists are reserved once per planner. On the gap example
// with 200 small spheres around its path, at states moved off the plan (each a refresh of the
// stage's lists), after a solve.
TEST(StageCulling, StagesAllocateNoHeapMemory) {
  Scenario sc = budgeted_example("gap.yaml");
  std::srand(3);
  auto r = [] { return std::rand() / double(RAND_MAX) - 0.5; };
  for (int i = 0; i < 200; ++i) {
    Obstacle ob;
    ob.shape = Obstacle::Shape::Ellipsoid;
    ob.center = Vec3(3.0 + 10.0 * r(), (r() < 0 ? -1.0 : 1.0) * (2.8 + 6.0 * std::abs(r())), 1.5 + 2.0 * r());
    ob.semi_axes = Vec3::Constant(0.1);
    sc.obstacles.push_back(ob);
  }
  plan::Planner planner(sc);
  ASSERT_TRUE(planner.safety().stage_culling());
  const plan::Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  const auto& cost = planner.trajectory_cost();
  solver::StageExpansion<model::SlungFirstOrder> e;
  std::vector<int> ids(sc.obstacles.size());
  long worst = 0;
  double sum = 0.0;
  for (int i = 0; i < 300; ++i) {
    const int k = 1 + i % (static_cast<int>(p.u.size()) - 1);
    model::State x = p.x[static_cast<std::size_t>(k)];
    x.segment<3>(Idx::xL) += Vec3(0.3 * r(), 2.0 * r(), 0.3 * r());
    const long before = g_allocations.load();
    sum += cost.stage(k, x, p.u[static_cast<std::size_t>(k)]);
    cost.stage_expansion(k, x, p.u[static_cast<std::size_t>(k)], e);
    sum += planner.safety().near_obstacles(x, ids.data());
    worst = std::max(worst, g_allocations.load() - before);
  }
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(worst, 0) << "heap allocations in the culled stages";
}

// The time-delay model's limits: the force's tilt cone and |u| <= f_max with u_z in the thrust
// range, and the tension floor (the delivered force's tension, affine in u_z).
TEST(Mpc, TimeDelayLimitsKeepTheConeTheRangeAndTheTension) {
  Scenario sc = budgeted_example("free.yaml");
  sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
  control::TimeDelayMpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  const model::SlungTimeDelay m = model::SlungTimeDelay::from(sc);
  const double t_lim = plan::tilt_setpoint_limit(sc);
  EXPECT_EQ(t_lim, sc.vehicle.max_tilt - plan::kTimeDelayTiltMargin);
  control::MpcStepInfo info;
  const model::Input u = mpc.step(0.0, m.rest_state(sc.goal_load + Vec3(15, -10, 0)), &info);
  const double tilt = std::atan2(std::hypot(u.x(), u.y()), u.z());
  EXPECT_LE(tilt, t_lim + 1e-9);
  EXPECT_GT(tilt, 0.9 * t_lim) << "a 18 m error should saturate the tilt";
  EXPECT_LE(u.norm(), sc.vehicle.thrust_max + 1e-9);
  EXPECT_GE(u.z(), sc.vehicle.thrust_min - 1e-9);
  mpc.reset();
  const model::State high = m.rest_state(sc.goal_load + Vec3(0, 0, 3));
  const model::Input ud = mpc.step(0.0, high, &info);
  EXPECT_TRUE(info.tension_floor);
  EXPECT_GE(m.tension(high, ud), sc.controller.min_tension_ratio * sc.load.mass * sc.gravity - 1e-9);
}

// Closed loop against the truth model (no noise): hover at a point, a 0.3 s push of 15 N on the
// vehicle displaces the load; the MPC brings it back within 5 cm and damps the swing.
TEST(Mpc, RejectsAPushInTheTruthModel) {
  Scenario sc = budgeted_example("free.yaml");
  sc.goal_load = sc.start_load;
  auto& ss = sc.simulation;
  ss.noise_position = ss.noise_velocity = ss.noise_attitude = ss.noise_cable_angle = ss.noise_cable_rate = 0.0;
  sim::SlungTruthModel truth = sim::SlungTruthModel::from(sc);
  truth.reset(sim::TruthState::at_rest(sc.start_load, sc.cable.length), truth.hover_setpoint());
  control::Mpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  sim::SensorModel sensor(ss, 1);
  double max_dev = 0.0, final_dev = 0.0, final_speed = 0.0;
  const int steps = static_cast<int>(6.0 / truth.dt());
  for (int k = 0; k < steps; ++k) {
    const double t = truth.time();
    if (k % 10 == 0) {
      const model::Input u = mpc.step(t, sensor.measure(truth.state()));
      truth.command(t, sim::setpoint_from_tilt(u(0), u(1), u(2), 0.0));
    }
    sim::ExternalForces ext;
    if (t >= 1.0 && t < 1.3) ext.vehicle = Vec3(15.0, -8.0, 0.0);
    truth.step(ext);
    const double dev = (truth.state().load_position - sc.goal_load).norm();
    max_dev = std::max(max_dev, dev);
    final_dev = dev;
    final_speed = truth.state().load_velocity.norm();
  }
  EXPECT_GT(max_dev, 0.1) << "the push should move the load noticeably";
  EXPECT_LT(final_dev, 0.05);
  EXPECT_LT(final_speed, 0.05);
}

TEST(Mpc, AdaptiveHorizonWithinLimits) {
  Scenario sc = budgeted_example("free.yaml");
  control::Mpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  control::MpcStepInfo info;
  model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  mpc.step(0.0, m.rest_state(sc.goal_load + Vec3(20, 0, 0)), &info);
  EXPECT_EQ(info.horizon, sc.controller.horizon_max);
  mpc.step(0.01, m.rest_state(sc.goal_load), &info);
  EXPECT_EQ(info.horizon, sc.controller.horizon_min);
  EXPECT_TRUE(info.warm);
}

// The MPC's limits are the planner's: the tilt cone r^2 + p^2 <= t^2 with t of
// plan::tilt_setpoint_limit (a far goal saturates it), and the tension floor.
TEST(Mpc, SaturatesOnThePlannersTiltConeAndTheTensionFloor) {
  Scenario sc = budgeted_example("free.yaml");
  control::Mpc mpc(sc);
  mpc.set_goal(sc.goal_load);
  control::MpcStepInfo info;
  model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  const double t_lim = plan::tilt_setpoint_limit(sc);
  const model::Input u = mpc.step(0.0, m.rest_state(sc.goal_load + Vec3(15, -10, 0)), &info);
  EXPECT_LE(std::hypot(u(1), u(2)), t_lim + 1e-12);
  EXPECT_GT(std::hypot(u(1), u(2)), 0.9 * t_lim) << "a 18 m error should saturate the tilt";
  EXPECT_NE(info.status, control::MpcStatus::Fallback);
  // Well above the goal, at rest: the MPC wants to drop (thrust down); the floor keeps the model's
  // tension at min_tension_ratio m_L g.
  mpc.reset();
  const model::State high = m.rest_state(sc.goal_load + Vec3(0, 0, 3));
  const model::Input ud = mpc.step(0.0, high, &info);
  const double t_min = sc.controller.min_tension_ratio * sc.load.mass * sc.gravity;
  EXPECT_TRUE(info.tension_floor);
  const plan::SafetyModel safety(sc, sc.planner);
  EXPECT_GE(safety.tension(high, ud), t_min - 1e-9);
}

TEST(Mpc, ThrustForTensionGivesThatTension) {
  Scenario sc = budgeted_example("free.yaml");
  model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  const plan::SafetyModel safety(sc, sc.planner);
  model::State x = m.rest_state(Vec3(0, 0, 1));
  x.segment<3>(Idx::q) = Vec3(0.3, -0.2, 1.0).normalized() * sc.cable.length;
  x.segment<3>(Idx::w) = Vec3(0.5, 0.8, 0.0);
  x(Idx::roll) = 0.2;
  x(Idx::pitch) = 0.1;
  for (double t_min : {0.1, 0.5, 2.0}) {
    const double f = plan::thrust_for_tension(x, t_min, sc.vehicle.mass, sc.load.mass);
    EXPECT_NEAR(safety.tension(x, model::Input(f, 0, 0)), t_min, 1e-9);
  }
}
