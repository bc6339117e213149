// The scaling table of docs/maps.md: reading, indexing and planning times against the number of
// obstacles (1..10^4 small spheres kept off the path) and of map points (10^4..10^6, off the
// path), for the single planner (the gap example) and the team planner (team_cluttered), each
// stage timed apart; and the forest example's conservatism (free space lost to the planner's
// ellipsoids near the path).
//   ./build/bench/slung_map_scaling [--quick | --single | --conservatism | --culling]
//     --single: the single rows only; --culling: the per-stage culling table (docs/maps.md).
// Times are the minimum of 5 runs of wall time (the development machine is shared).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "slung/core/timing.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/io/result_io.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/jobs/single.hpp"
#include "slung/map/point_map.hpp"
#include "slung/map/readers.hpp"
#include "slung/model/first_order.hpp"
#include "slung/plan/near_obstacles.hpp"
#include "slung/plan/planner.hpp"
#include "slung/plan/safety.hpp"
#if __has_include("slung/jobs/team.hpp") && defined(SLUNG_HAVE_TEAM)
#include "slung/jobs/team.hpp"
#define SLUNG_BENCH_TEAM 1
#endif

using namespace slung;
using Clock = std::chrono::steady_clock;

namespace {

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Small spheres (radius 0.1 m) on a plane band beside the scene, far from its path.
std::string spheres_yaml(int n, double y0, double y1, double x0, double x1, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(0.5, 2.5);
  std::string s;
  for (int i = 0; i < n; ++i)
    s += fmt::format("  - {{shape: ellipsoid, center: [{:.3f}, {:.3f}, {:.3f}], semi_axes: [0.1, 0.1, 0.1]}}\n", ux(rng), uy(rng),
                     uz(rng));
  return s;
}

// A binary PLY of n points (trunk-like columns) in [x0, x1] x [y0, y1] x [0, 3].
void write_cloud(const std::string& path, std::size_t n, double x0, double x1, double y0, double y1) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), ua(0, 2 * M_PI);
  std::string body;
  body.reserve(12 * n);
  const std::size_t per_trunk = 2000;
  for (std::size_t t = 0; t * per_trunk < n; ++t) {
    const double cx = ux(rng), cy = uy(rng), r = 0.2;
    for (std::size_t k = 0; k < per_trunk && t * per_trunk + k < n; ++k) {
      const double a = ua(rng);
      const float p[3] = {static_cast<float>(cx + r * std::cos(a)), static_cast<float>(cy + r * std::sin(a)),
                          static_cast<float>(3.0 * static_cast<double>(k) / per_trunk)};
      body.append(reinterpret_cast<const char*>(p), sizeof p);
    }
  }
  std::ofstream(path, std::ios::binary) << fmt::format(
      "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n",
      n)
                                        << body;
}

struct Row {
  std::string what;
  double read_ms = 0, index_ms = 0, plan_ms = 0, plan_cpu_ms = 0, planner_ms = 0, write_ms = 0;
  std::string status;
};

void print(const Row& r) {
  const std::string planner = r.planner_ms > 0.0 ? fmt::format("{:.0f}", r.planner_ms) : "-";  // team: no such timing
  std::printf("| %s | %.0f | %.0f | %.0f | %.0f | %s | %.0f | %s |\n", r.what.c_str(), r.read_ms, r.index_ms, r.plan_ms,
              r.plan_cpu_ms, planner.c_str(), r.write_ms, r.status.c_str());
  std::fflush(stdout);
}

template <class F>
Row run(const std::string& what, const std::string& yaml_path, F plan) {
  Row row;
  row.what = what;
  auto t0 = Clock::now();
  Scenario sc = io::load_scenario(yaml_path);
  row.read_ms = ms_since(t0);
  if (sc.point_map) {  // reading and indexing apart: read the points again, then index them
    t0 = Clock::now();
    auto pts = map::read_ply(sc.point_map->source());
    row.read_ms = ms_since(t0);
    t0 = Clock::now();
    map::PointMap again(std::move(pts), sc.point_map->radius(), "", "");
    (void)again.obstacles(sc.map.block_size);  // the single planner's obstacles, as the reader does
    row.index_ms = ms_since(t0);
  }
  // The minimum of five plans (the development machine is shared: single runs vary by 2-3x).
  std::vector<double> plan_ms, plan_cpu_ms, planner_ms;
  Result r;
  for (int rep = 0; rep < 5; ++rep) {
    t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    r = plan(sc);
    plan_cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    plan_ms.push_back(ms_since(t0));
    if (const auto* t = r.timing_as<SinglePlanTiming>()) planner_ms.push_back(t->planner_ms);
  }
  auto minimum = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); };
  row.plan_ms = minimum(plan_ms);
  row.plan_cpu_ms = minimum(plan_cpu_ms);
  row.planner_ms = minimum(planner_ms);
  r.scenario = sc;
  t0 = Clock::now();
  const std::string json = io::result_to_json(r).dump();
  row.write_ms = ms_since(t0);
  row.status = std::string(to_string(r.status));
  return row;
}

// Free space lost: sampled points near the plan's path (within 1.5 m of the load's straight line,
// z in [0.3, 3]) that are outside the map's balls but inside one of the planner's ellipsoids
// (with the margin), over those outside the map's balls.
void conservatism(const std::string& name, const std::string& yaml, double block) {
  Scenario sc = io::load_scenario(yaml);
  sc.map.block_size = block;
  plan::NearObstacles near(sc);
  const Vec3 a = sc.start_load, b = sc.goal_load;
  // What the planner sees along the straight line (hovering states), as its first round does.
  for (int i = 0; i <= 300; ++i) {
    model::State x = model::State::Zero();
    x.segment<3>(model::Idx::xL) = a + (b - a) * (i / 300.0);
    x(model::Idx::q + 2) = sc.cable.length;
    near.gather(x, 3.0 * plan::kGatherBelow);
  }
  const Scenario ps = near.planning_scenario();
  double z_lo, z_hi;
  plan::flight_slab(ps, z_lo, z_hi);
  std::vector<geometry::Ellipsoid> es;
  for (const auto& ob : ps.obstacles) {
    geometry::Ellipsoid e = geometry::enclosing_ellipsoid(ob, z_lo, z_hi);
    Eigen::SelfAdjointEigenSolver<Mat3> s(e.shape);
    const Vec3 ax = (s.eigenvalues().cwiseSqrt().array() + sc.planner.margin).matrix();
    e.shape = s.eigenvectors() * ax.cwiseAbs2().asDiagonal() * s.eigenvectors().transpose();
    es.push_back(e);
  }
  std::vector<Mat3> inv;
  for (const auto& e : es) inv.push_back(e.shape.inverse());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ut(0, 1), uy(-1.5, 1.5), uz(0.3, 3.0);
  int free_pts = 0, lost = 0, lost_margin_only = 0;
  for (int s = 0; s < 200000; ++s) {
    const Vec3 p = a + (b - a) * ut(rng) + Vec3(0, uy(rng), 0);
    const Vec3 q(p.x(), p.y(), uz(rng));
    if (sc.point_map->distance(q) <= 0.0) continue;
    ++free_pts;
    bool in = false;
    for (std::size_t i = 0; i < es.size() && !in; ++i) {
      const Vec3 d = q - es[i].center;
      in = d.dot(inv[i] * d) <= 1.0;
    }
    if (in) ++lost;
    // What the margin alone costs: free points within planner.margin of the map's balls.
    if (sc.point_map->distance(q) <= sc.planner.margin) ++lost_margin_only;
  }
  std::printf("| %s | %.2f | %zu | %.1f %% | %.1f %% |\n", name.c_str(), block, ps.obstacles.size(), 100.0 * lost / free_pts,
              100.0 * lost_margin_only / free_pts);
}

// Culling per stage: the gap example with n small spheres in a band 2.8-6 m beside its path
// (within the relevance radii of its states, not on the way), planned (plan_to_goal) on every
// obstacle without culling, on every obstacle with culling per stage, and on the near set
// (plan_to_goal_near: lazy rounds, culling per stage from planner.stage_culling_from).
void culling_table(const std::string& src) {
  std::printf("| obstacles | all, no culling [ms] | all, culling per stage [ms] | near set, lazy rounds [ms] | "
              "culled = full | lazy vs full: max |dx_L| [m] |\n|---|---|---|---|---|---|\n");
  const Scenario gap = io::load_scenario(src + "/examples/gap.yaml");
  for (int n : {0, 2, 6, 14, 30, 100, 300, 1000, 3000}) {
    Scenario sc = gap;
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> ux(-1.0, 7.0), uy(2.8, 6.0), uz(0.5, 2.5), side(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      Obstacle ob;
      ob.shape = Obstacle::Shape::Ellipsoid;
      ob.center = Vec3(ux(rng), (side(rng) < 0.5 ? -1.0 : 1.0) * uy(rng), uz(rng));
      ob.semi_axes = Vec3::Constant(0.1);
      sc.obstacles.push_back(ob);
    }
    const model::SlungFirstOrder m = model::SlungFirstOrder::from(sc);
    const model::State x0 = m.rest_state(sc.start_load);
    auto timed = [&](auto f, plan::Plan& out) {
      double best = 1e300;
      for (int rep = 0; rep < (n >= 1000 ? 2 : 6); ++rep) {
        const auto t0 = Clock::now();
        out = f();
        best = std::min(best, ms_since(t0));
      }
      return best;
    };
    plan::Plan full, culled, lazy;
    Scenario off = sc, on = sc;
    off.planner.stage_culling_from = 1000000000;
    on.planner.stage_culling_from = 0;
    const double t_full = timed([&] { return plan::plan_to_goal<model::SlungFirstOrder>(off, x0, sc.goal_load); }, full);
    const double t_cull = timed([&] { return plan::plan_to_goal<model::SlungFirstOrder>(on, x0, sc.goal_load); }, culled);
    const double t_lazy =
        timed([&] { return plan::plan_to_goal_near<model::SlungFirstOrder>(sc, x0, sc.goal_load); }, lazy);
    const bool same = full.x == culled.x && full.u == culled.u;
    double dx = full.x.size() == lazy.x.size() ? 0.0 : -1.0;
    for (std::size_t k = 0; dx >= 0.0 && k < full.x.size(); ++k)
      dx = std::max(dx, (full.x[k] - lazy.x[k]).segment<3>(model::Idx::xL).norm());
    std::printf("| %zu | %.0f | %.0f | %.0f | %s | %s |\n", sc.obstacles.size(), t_full, t_cull, t_lazy,
                same ? "yes" : "NO", dx < 0 ? "lengths differ" : fmt::format("{:.2g}", dx).c_str());
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const bool conservatism_only = argc > 1 && std::string(argv[1]) == "--conservatism";
  const bool single_only = argc > 1 && std::string(argv[1]) == "--single";
  const std::string src = SLUNG_SOURCE_DIR;
  if (argc > 1 && std::string(argv[1]) == "--culling") {
    culling_table(src);
    return 0;
  }
  if (argc > 1 && !quick && !conservatism_only && !single_only) {
    std::printf("usage: slung_map_scaling [--quick | --single | --conservatism | --culling]\n");
    return 2;
  }
  const auto dir = std::filesystem::temp_directory_path() / "slung_map_scaling";
  std::filesystem::create_directories(dir);
  if (!conservatism_only) {
    std::printf("| scene | read [ms] | index [ms] | plan (job) [ms] | plan, process CPU [ms] | planner [ms] | result JSON [ms] | status |\n"
                "|---|---|---|---|---|---|---|---|\n");
    const std::string gap = slurp(src + "/examples/gap.yaml");
    std::vector<int> counts = {0, 1, 10, 100, 1000, 10000};
    if (quick) counts = {0, 100};
    for (int n : counts) {
      std::string y = gap;
      if (n > 0) {
        const auto pos = y.find("obstacles:\n");
        y.insert(y.find('\n', y.find("lower", pos)) + 1, spheres_yaml(n, 5.0, 60.0, -30.0, 36.0, 1));
      }
      const std::string p = (dir / fmt::format("gap_{}.yaml", n)).string();
      std::ofstream(p) << y;
      print(run(fmt::format("single, gap + {} spheres", n), p, [](const Scenario& sc) { return jobs::plan_single(sc); }));
    }
    std::vector<std::size_t> sizes = {10000, 100000, 1000000};
    if (quick) sizes = {10000};
    for (std::size_t n : sizes) {
      const std::string cloud = (dir / fmt::format("cloud_{}.ply", n)).string();
      write_cloud(cloud, n, -30.0, 36.0, 5.0, 60.0);
      std::string y = gap + fmt::format("map: {{point_cloud: cloud_{}.ply, resolution: 0.1}}\n", n);
      const std::string p = (dir / fmt::format("gap_cloud_{}.yaml", n)).string();
      std::ofstream(p) << y;
      print(run(fmt::format("single, gap + {} points", n), p, [](const Scenario& sc) { return jobs::plan_single(sc); }));
    }
  #ifdef SLUNG_BENCH_TEAM
    const std::string team = slurp(src + "/examples/team_cluttered.yaml");
    if (single_only) counts.clear(), sizes.clear();
    for (int n : counts) {
      std::string y = team;
      if (n > 0) {
        y.insert(y.find('\n', y.find("name: right")) + 1, spheres_yaml(n, 5.0, 60.0, -30.0, 36.0, 2));
      }
      const std::string p = (dir / fmt::format("team_{}.yaml", n)).string();
      std::ofstream(p) << y;
      print(run(fmt::format("team, cluttered + {} spheres", n), p, [](const Scenario& sc) { return jobs::plan_team(sc); }));
    }
    for (std::size_t n : sizes) {
      std::string y = team + fmt::format("map: {{point_cloud: cloud_{}.ply, resolution: 0.1}}\n", n);
      const std::string p = (dir / fmt::format("team_cloud_{}.yaml", n)).string();
      std::ofstream(p) << y;
      print(run(fmt::format("team, cluttered + {} points", n), p, [](const Scenario& sc) { return jobs::plan_team(sc); }));
    }
  #endif
  }
  const std::string forest = src + "/examples/forest_map.yaml";
  if (std::filesystem::exists(src + "/examples/maps/forest.ply") && !conservatism_only) {
    print(run("single, forest example", forest, [](const Scenario& sc) { return jobs::plan_single(sc); }));
#ifdef SLUNG_BENCH_TEAM
    if (!single_only)
      print(run("team, forest example", src + "/examples/team_forest_map.yaml", [](const Scenario& sc) { return jobs::plan_team(sc); }));
#endif
  }
  if (single_only) return 0;
  std::printf("\n| map | block [m] | obstacles near the path | free space lost to the ellipsoids | of which within the margin |\n"
              "|---|---|---|---|---|\n");
  for (double b : {0.2, 0.4, 0.8}) {
    if (std::filesystem::exists(src + "/examples/maps/forest.ply")) conservatism("forest", forest, b);
    if (std::filesystem::exists(src + "/examples/maps/warehouse.bt"))
      conservatism("warehouse", src + "/examples/warehouse_map.yaml", b);
  }
  return 0;
}
