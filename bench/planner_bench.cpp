// Benchmarks: planner cold solve, warm-started replan and MPC step on the examples
// (examples/{gap,zigzag,free}.yaml). Times are thread CPU time (UseRealTime is not set:
// Google Benchmark measures CPU time of the benchmark thread, robust to machine load).
// Counters: iLQR iterations and AL outer iterations of the last solve.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "slung/control/mpc.hpp"
#include "slung/control/reference.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/planner.hpp"

namespace {

using slung::model::Idx;
using slung::model::Input;
using slung::model::State;

slung::Scenario scenario(const std::string& name) {
  return slung::io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/" + name + ".yaml");
}

void BM_PlannerCold(benchmark::State& st, const std::string& name) {
  slung::Scenario sc = scenario(name);
  slung::plan::Planner planner(sc);
  planner.set_time_budget(0.0);  // iteration budgets only: the same work on every repetition
  const State x0 = planner.model().rest_state(sc.start_load);
  slung::plan::Plan p;
  for (auto _ : st) {
    p = planner.plan(x0, sc.goal_load);
    benchmark::DoNotOptimize(p.x.data());
  }
  st.counters["iters"] = p.info.iterations;
  st.counters["outer"] = p.info.outer_iterations;
  st.counters["solved"] = p.info.status == slung::Status::Solved ? 1 : 0;
  st.counters["cost"] = p.info.cost;
}

// A planner with the example's cold plan and its sampled reference (the warm and MPC benchmarks
// run along it).
struct ColdPlan {
  slung::Scenario sc;
  slung::plan::Planner planner;
  slung::plan::Plan plan;
  slung::control::Reference ref;
  explicit ColdPlan(const std::string& name) : sc(scenario(name)), planner(sc) {
    planner.set_time_budget(0.0);
    plan = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
    ref = slung::control::make_reference(planner.model(), plan, 0.01);
  }
};

// Replans every 0.1 s along the cold plan's own prediction, warm-started from the previous plan
// (what the closed loop does at 10 Hz), cycling over the first 3 s of the flight.
void BM_PlannerWarm(benchmark::State& st, const std::string& name) {
  ColdPlan c(name);
  slung::plan::Plan prev = c.plan;
  int i = 0, iters = 0, n = 0;
  for (auto _ : st) {
    ++i;
    if (0.1 * i > std::min(3.0, c.ref.t_end() - 0.5)) {
      // Back to the start: the cold plan (with its own multipliers) seeds the first replan again.
      st.PauseTiming();
      i = 1;
      prev = c.plan;
      st.ResumeTiming();
    }
    const double t = 0.1 * i;
    State xs;
    Input us;
    c.ref.sample(t, xs, us);
    slung::plan::Plan q = c.planner.plan(xs, c.sc.goal_load, t, &prev);
    iters += q.info.iterations;
    ++n;
    prev = std::move(q);
  }
  st.counters["iters"] = n ? static_cast<double>(iters) / n : 0.0;
}

void BM_MpcStep(benchmark::State& st, const std::string& name) {
  const ColdPlan c(name);
  const slung::control::Reference& ref = c.ref;
  slung::control::Mpc mpc(c.sc);
  mpc.set_goal(c.sc.goal_load);
  mpc.set_reference(&ref);
  const int steps = static_cast<int>((ref.t_end() - 0.1) / 0.01);
  int i = 0;
  unsigned s = 12345;
  for (auto _ : st) {
    const double t = 0.01 * (i % steps);
    st.PauseTiming();
    State xs;
    Input us;
    ref.sample(t, xs, us);
    s = s * 1103515245u + 12345u;
    xs(Idx::xL) += 0.01 * ((s >> 16) % 2001 / 1000.0 - 1.0);
    st.ResumeTiming();
    benchmark::DoNotOptimize(mpc.step(t, xs));
    ++i;
  }
}

// Kernels of one iLQR iteration, on the states of the gap example's cold plan (cycled): the RK4
// step, its exact Jacobians, and the state constraints (values only / with gradients).
void BM_ModelStep(benchmark::State& st) {
  ColdPlan c("gap");
  const auto& m = c.planner.model();
  State next;
  std::size_t k = 0;
  for (auto _ : st) {
    m.step(c.plan.x[k], c.plan.u[k], c.plan.dt, next);
    benchmark::DoNotOptimize(next.data());
    k = (k + 1) % c.plan.u.size();
  }
}

void BM_ModelStepJacobians(benchmark::State& st) {
  ColdPlan c("gap");
  const auto& m = c.planner.model();
  State next;
  slung::model::StateMatrix A;
  slung::model::InputMatrix B;
  std::size_t k = 0;
  for (auto _ : st) {
    m.step_jacobians(c.plan.x[k], c.plan.u[k], c.plan.dt, next, A, B);
    benchmark::DoNotOptimize(A.data());
    benchmark::DoNotOptimize(B.data());
    k = (k + 1) % c.plan.u.size();
  }
}

void BM_StateConstraints(benchmark::State& st, bool gradient) {
  ColdPlan c("gap");
  const auto& safety = c.planner.safety();
  std::vector<double> v(safety.num_state());
  std::vector<State> g(safety.num_state());
  std::size_t k = 0;
  for (auto _ : st) {
    safety.state_constraints(c.plan.x[k], v.data(), gradient ? g.data() : nullptr);
    benchmark::DoNotOptimize(v.data());
    benchmark::DoNotOptimize(g.data());
    k = (k + 1) % c.plan.x.size();
  }
}

}  // namespace

BENCHMARK(BM_ModelStep)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelStepJacobians)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_StateConstraints, values, false)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_StateConstraints, gradients, true)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_PlannerCold, gap, std::string("gap"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlannerCold, zigzag, std::string("zigzag"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlannerCold, free, std::string("free"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlannerWarm, gap, std::string("gap"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlannerWarm, zigzag, std::string("zigzag"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlannerWarm, free, std::string("free"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MpcStep, gap, std::string("gap"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MpcStep, zigzag, std::string("zigzag"))->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
