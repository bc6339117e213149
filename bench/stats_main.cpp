// Per-call distributions (median/mean/min/max) of the planner cold solve, the warm replan and the
// MPC step, in thread CPU time (clock_gettime(CLOCK_THREAD_CPUTIME_ID)) and wall time.
//   ./build-perf/bench/slung_bench_stats [gap zigzag free] [--repeats N]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "slung/control/mpc.hpp"
#include "slung/control/reference.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/plan/planner.hpp"

namespace {
using slung::model::Idx;
using slung::model::Input;
using slung::model::State;

double cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}
double wall_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void print(const char* what, std::vector<double> v) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  const double med = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  std::printf("  %-14s n %4zu  median %8.3f  mean %8.3f  min %8.3f  max %8.3f ms\n", what, v.size(), med, mean,
              v.front(), v.back());
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> names;
  int repeats = 10;
  bool only_cold = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--cold")) only_cold = true;
    else names.push_back(argv[i]);
  }
  if (names.empty()) names = {"gap", "zigzag", "free"};
  for (const auto& name : names) {
    const bool is_path = name.size() > 5 && name.substr(name.size() - 5) == ".yaml";
    slung::Scenario sc = slung::io::load_scenario(is_path ? name : std::string(SLUNG_SOURCE_DIR) + "/examples/" + name + ".yaml");
    slung::plan::Planner planner(sc);
    planner.set_time_budget(0.0);
    const State x0 = planner.model().rest_state(sc.start_load);
    std::vector<double> cold_cpu, cold_wall, warm_cpu, warm_wall, mpc_cpu;
    slung::plan::Plan p;
    for (int r = 0; r < repeats; ++r) {
      const double c0 = cpu_ms(), w0 = wall_ms();
      p = planner.plan(x0, sc.goal_load);
      cold_cpu.push_back(cpu_ms() - c0);
      cold_wall.push_back(wall_ms() - w0);
    }
    std::printf("%s: cold status %s, %d iLQR / %d outer iterations, cost %.3f, violation %.2g\n", name.c_str(),
                std::string(slung::to_string(p.info.status)).c_str(), p.info.iterations, p.info.outer_iterations,
                p.info.cost, p.info.max_violation);
    print("cold cpu", cold_cpu);
    print("cold wall", cold_wall);
    if (only_cold) continue;
    const slung::control::Reference ref = slung::control::make_reference(planner.model(), p, 0.01);
    slung::plan::Plan prev = p;
    int warm_iters = 0, warm_solved = 0;
    for (int i = 1;; ++i) {
      const double t = 0.1 * i;
      if (t > ref.t_end() - 0.5) break;
      State xs;
      Input us;
      ref.sample(t, xs, us);
      const double c0 = cpu_ms(), w0 = wall_ms();
      slung::plan::Plan q = planner.plan(xs, sc.goal_load, t, &prev);
      warm_cpu.push_back(cpu_ms() - c0);
      warm_wall.push_back(wall_ms() - w0);
      warm_iters += q.info.iterations;
      warm_solved += q.info.status == slung::Status::Solved;
      prev = std::move(q);
    }
    std::printf("  warm: %zu replans, %d solved, %.1f iLQR iterations on average\n", warm_cpu.size(), warm_solved,
                warm_cpu.empty() ? 0.0 : double(warm_iters) / warm_cpu.size());
    print("warm cpu", warm_cpu);
    print("warm wall", warm_wall);
    slung::control::Mpc mpc(sc);
    mpc.set_goal(sc.goal_load);
    mpc.set_reference(&ref);
    unsigned s = 12345;
    const int steps = static_cast<int>((ref.t_end() - 0.1) / 0.01);
    for (int i = 0; i < steps; ++i) {
      const double t = 0.01 * i;
      State xs;
      Input us;
      ref.sample(t, xs, us);
      s = s * 1103515245u + 12345u;
      xs(Idx::xL) += 0.01 * ((s >> 16) % 2001 / 1000.0 - 1.0);
      const double c0 = cpu_ms();
      mpc.step(t, xs);
      if (i > 0) mpc_cpu.push_back(cpu_ms() - c0);
    }
    print("mpc step cpu", mpc_cpu);
  }
  return 0;
}
