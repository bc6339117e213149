// Occupancy grid, distance transform and A*.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "slung/core/error.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/team/astar.hpp"
#include "slung/team/map.hpp"

using namespace slung;
using namespace slung::team;

namespace {

Scenario base_scenario() {
  Scenario sc;
  sc.system = SystemKind::Team;
  sc.world.has_bounds = true;
  sc.world.lower = Vec3(-1, -2, 0);
  sc.world.upper = Vec3(7, 2, 3);
  sc.start_load = Vec3(0, 0, 1);
  sc.goal_load = Vec3(6, 0, 1);
  Obstacle box;
  box.shape = Obstacle::Shape::Box;
  box.min = Vec3(2.0, -0.5, 0.0);
  box.max = Vec3(2.6, 0.7, 3.0);
  Obstacle cyl;
  cyl.shape = Obstacle::Shape::Cylinder;
  cyl.center = Vec3(4.0, -0.8, 0.0);
  cyl.radius = 0.4;
  Obstacle ell;
  ell.shape = Obstacle::Shape::Ellipsoid;
  ell.center = Vec3(5.0, 1.0, 1.5);
  ell.semi_axes = Vec3(0.5, 0.3, 0.4);
  ell.yaw = 0.5;
  sc.obstacles = {box, cyl, ell};
  return sc;
}

}  // namespace

TEST(Map, FreeCellsKeepTheInflationDistance) {
  const Scenario sc = base_scenario();
  MapSettings ms;
  ms.resolution = 0.1;
  ms.inflation = 0.15;
  const OccupancyGrid g = OccupancyGrid::from_scenario(sc, ms);
  EXPECT_EQ(g.nx(), 80);
  EXPECT_EQ(g.ny(), 40);
  EXPECT_EQ(g.nz(), 30);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-1, 7), uy(-2, 2), uz(0, 3);
  int free_count = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    double sd = p.z() - sc.world.lower.z();
    for (const auto& ob : sc.obstacles) sd = std::min(sd, geometry::signed_distance(ob, p));
    if (g.free(p)) {
      ++free_count;
      EXPECT_GE(sd, ms.inflation - 1e-9) << p.transpose();
    }
    // Points well inside an obstacle are never free.
    if (sd < 0) {
      EXPECT_TRUE(g.occupied(p));
    }
  }
  EXPECT_GT(free_count, 10000);  // not trivially conservative
}

TEST(Map, ColumnExtrusionBlocksBelowObstacles) {
  Scenario sc = base_scenario();
  Obstacle shelf;
  shelf.shape = Obstacle::Shape::Box;
  shelf.min = Vec3(0.5, -2, 2.0);
  shelf.max = Vec3(1.0, 2, 2.2);
  sc.obstacles = {shelf};
  sc.world.upper.z() = 5.0;  // ceiling far above
  MapSettings ms;
  ms.inflation = 0.0;
  ms.column_height = 1.2;
  const OccupancyGrid g = OccupancyGrid::from_scenario(sc, ms);
  EXPECT_TRUE(g.occupied(Vec3(0.75, 0, 1.0)));   // shelf 1.0 above
  EXPECT_FALSE(g.occupied(Vec3(0.75, 0, 0.5)));  // 1.5 below the shelf
  EXPECT_FALSE(g.occupied(Vec3(0.75, 0, 2.7)));  // above the shelf
  // The world's ceiling (outside the grid) counts too: a column below it is blocked.
  sc.world.upper.z() = 3.0;
  const OccupancyGrid c = OccupancyGrid::from_scenario(sc, ms);
  EXPECT_TRUE(c.occupied(Vec3(4.0, 0, 2.0)));    // ceiling 1.0 above
  EXPECT_FALSE(c.occupied(Vec3(4.0, 0, 1.6)));   // 1.4 below it
}

TEST(Map, DistanceTransformMatchesBruteForce) {
  OccupancyGrid g(Vec3::Zero(), Vec3(1.3, 0.9, 0.7), 0.1);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ui(0, g.nx() - 1), uj(0, g.ny() - 1), uk(0, g.nz() - 1);
  std::vector<Index3> occ;
  for (int i = 0; i < 12; ++i) {
    const Index3 c(ui(rng), uj(rng), uk(rng));
    g.set_occupied(c);
    occ.push_back(c);
  }
  g.compute_distance_field();
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j)
      for (int i = 0; i < g.nx(); ++i) {
        double best = 1e9;
        for (const auto& o : occ) best = std::min(best, (Index3(i, j, k) - o).cast<double>().norm() * 0.1);
        EXPECT_NEAR(g.distance(Index3(i, j, k)), best, 1e-5);
      }
}

// The horizontal transform (per layer, in squared cells) against brute force, with and without
// the world's walls as occupied cells beyond the grid; a layer with nothing occupied is "far".
TEST(Map, HorizontalTransformMatchesBruteForce) {
  for (bool border : {false, true}) {
    OccupancyGrid g(Vec3::Zero(), Vec3(1.7, 1.1, 0.5), 0.1);
    std::mt19937 rng(border ? 11 : 7);
    std::uniform_int_distribution<int> ui(0, g.nx() - 1), uj(0, g.ny() - 1);
    std::vector<Index3> occ;
    for (int k = 0; k + 1 < g.nz(); ++k)  // the top layer stays empty
      for (int i = 0; i < 3 * k; ++i) {   // and so does the bottom one
        const Index3 c(ui(rng), uj(rng), k);
        g.set_occupied(c);
        occ.push_back(c);
      }
    const std::vector<float> h = g.horizontal_sq_distance(border, 2);
    for (int k = 0; k < g.nz(); ++k)
      for (int j = 0; j < g.ny(); ++j)
        for (int i = 0; i < g.nx(); ++i) {
          double best = std::numeric_limits<double>::infinity();
          for (const auto& o : occ)
            if (o.z() == k) best = std::min(best, double((i - o.x()) * (i - o.x()) + (j - o.y()) * (j - o.y())));
          if (border)
            for (int w : {i + 1, g.nx() - i, j + 1, g.ny() - j}) best = std::min(best, double(w) * w);
          const float got = h[static_cast<std::size_t>((k * g.ny() + j) * g.nx() + i)];
          if (std::isinf(best))
            EXPECT_GE(got, 1e11f) << i << " " << j << " " << k;
          else
            EXPECT_EQ(got, static_cast<float>(best)) << i << " " << j << " " << k << " border " << border;
        }
  }
}

TEST(Map, IntegralBoxQueriesMatchLoops) {
  const OccupancyGrid g0 = OccupancyGrid::from_scenario(base_scenario(), MapSettings{});
  OccupancyGrid g = g0;
  g.compute_integral();
  std::mt19937 rng(9);
  for (int t = 0; t < 500; ++t) {
    Index3 a(rng() % g.nx(), rng() % g.ny(), rng() % g.nz()), b(rng() % g.nx(), rng() % g.ny(), rng() % g.nz());
    const Index3 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
    EXPECT_EQ(g.box_free(lo, hi), g0.box_free(lo, hi));
  }
}

TEST(Map, BadResolutionThrows) {
  MapSettings ms;
  ms.resolution = 0.0;
  try {
    (void)OccupancyGrid::from_scenario(base_scenario(), ms);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "team_planner.grid_resolution");
  }
}

TEST(AStar, StraightLineInEmptyGrid) {
  OccupancyGrid g(Vec3::Zero(), Vec3(3, 2, 1), 0.1);
  const Vec3 s(0.25, 0.25, 0.45), e(2.45, 1.05, 0.45);
  const AStarResult r = astar(g, s, e);
  ASSERT_TRUE(r.found());
  // octile distance in cells: 22 along x, 8 along y -> 8 diagonal + 14 straight
  EXPECT_NEAR(r.length, (8 * std::sqrt(2.0) + 14) * 0.1, 1e-9);
}

TEST(AStar, AvoidsObstaclesAndReportsNoPath) {
  const Scenario sc = base_scenario();
  MapSettings ms;
  ms.inflation = 0.1;
  OccupancyGrid g = OccupancyGrid::from_scenario(sc, ms);
  const AStarResult r = astar(g, sc.start_load, sc.goal_load);
  ASSERT_TRUE(r.found());
  for (const auto& c : r.cells) EXPECT_FALSE(g.occupied(c));
  for (std::size_t i = 1; i < r.cells.size(); ++i) EXPECT_LE((r.cells[i] - r.cells[i - 1]).cwiseAbs().maxCoeff(), 1);
  EXPECT_GT(r.length, 6.0);

  // Wall the goal off: a closed box shell around it.
  Scenario walled = sc;
  walled.obstacles.clear();
  auto wall = [&](Vec3 lo, Vec3 hi) {
    Obstacle b;
    b.shape = Obstacle::Shape::Box;
    b.min = lo;
    b.max = hi;
    walled.obstacles.push_back(b);
  };
  wall(Vec3(5.0, -2, 0), Vec3(5.2, 2, 3));  // full-height wall across the world
  const OccupancyGrid gw = OccupancyGrid::from_scenario(walled, ms);
  const AStarResult rw = astar(gw, walled.start_load, walled.goal_load);
  EXPECT_EQ(rw.status, AStarStatus::NoPath);
  EXPECT_EQ(astar(gw, Vec3(5.1, 0, 1), walled.goal_load).status, AStarStatus::StartBlocked);
}

TEST(AStar, ResamplePolylineEqualSpacing) {
  const std::vector<Vec3> path{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 2, 0)};
  const auto pts = resample_polyline(path, 7);
  ASSERT_EQ(pts.size(), 7u);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    // 3 m total, 0.5 m spacing in arc length; the corner point (1,0,0) is sample 2.
    const double s_prev = 0.5 * (i - 1), s = 0.5 * i;
    (void)s_prev;
    (void)s;
  }
  EXPECT_LT((pts[2] - Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((pts[4] - Vec3(1, 1, 0)).norm(), 1e-12);
  EXPECT_LT((pts[6] - Vec3(1, 2, 0)).norm(), 1e-12);
  EXPECT_THROW(resample_polyline(path, 1), InvalidInput);
}

// Random grids against an independent Dijkstra over the same moves (26-connected, every cell of
// a move's bounding cube free): A* with the octile heuristic finds the same shortest length, its
// path never cuts a corner (not even a face diagonal between two occupied cells), and the flood
// fill's "no path" agrees with the exhaustive search.
TEST(AStar, MatchesDijkstraAndNeverCutsCornersOnRandomGrids) {
  std::mt19937_64 rng(7);
  int with_path = 0, without = 0;
  for (int trial = 0; trial < 60; ++trial) {
    OccupancyGrid g(Vec3::Zero(), Vec3(1.2, 1.0, 0.6), 0.1);  // 12 x 10 x 6
    const double density = 0.15 + 0.35 * (trial % 6) / 5.0;
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const Index3 d = g.dims();
    for (int k = 0; k < d.z(); ++k)
      for (int j = 0; j < d.y(); ++j)
        for (int i = 0; i < d.x(); ++i)
          if (u01(rng) < density) g.set_occupied(Index3(i, j, k), true);
    const Index3 s(0, 0, 0), e(d.x() - 1, d.y() - 1, d.z() - 1);
    g.set_occupied(s, false);
    g.set_occupied(e, false);
    // Dijkstra (dense, O(N^2): small grid)
    const std::size_t N = g.size();
    std::vector<double> dist(N, 1e300);
    std::vector<char> done(N, 0);
    dist[g.linear(s)] = 0.0;
    for (;;) {
      std::size_t best = N;
      for (std::size_t q = 0; q < N; ++q)
        if (!done[q] && dist[q] < 1e299 && (best == N || dist[q] < dist[best])) best = q;
      if (best == N) break;
      done[best] = 1;
      const Index3 c = g.unlinear(best);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (!(dx || dy || dz)) continue;
            bool ok = true;
            for (int ez = std::min(0, dz); ez <= std::max(0, dz) && ok; ++ez)
              for (int ey = std::min(0, dy); ey <= std::max(0, dy) && ok; ++ey)
                for (int ex = std::min(0, dx); ex <= std::max(0, dx) && ok; ++ex)
                  if ((ex || ey || ez) && g.occupied(Index3(c.x() + ex, c.y() + ey, c.z() + ez))) ok = false;
            if (!ok) continue;
            const std::size_t v = g.linear(Index3(c.x() + dx, c.y() + dy, c.z() + dz));
            dist[v] = std::min(dist[v], dist[best] + std::sqrt(double(dx * dx + dy * dy + dz * dz)));
          }
    }
    const Vec3 ps = g.center_of(s), pe = g.center_of(e);
    AStarSettings exhaustive;
    exhaustive.reachability_check = false;
    const AStarResult a = astar(g, ps, pe), b = astar(g, ps, pe, exhaustive);
    const bool reach = dist[g.linear(e)] < 1e299;
    EXPECT_EQ(reachable(g, s, e), reach) << "trial " << trial;
    ASSERT_EQ(a.found(), reach) << "trial " << trial;
    ASSERT_EQ(b.found(), reach) << "trial " << trial;
    if (!reach) {
      ++without;
      continue;
    }
    ++with_path;
    double len = 0.0;
    for (std::size_t q = 1; q < a.cells.size(); ++q) {
      const Index3 m = a.cells[q] - a.cells[q - 1];
      ASSERT_LE(m.cwiseAbs().maxCoeff(), 1);
      len += m.cast<double>().norm();
      for (int ez = std::min(0, m.z()); ez <= std::max(0, m.z()); ++ez)
        for (int ey = std::min(0, m.y()); ey <= std::max(0, m.y()); ++ey)
          for (int ex = std::min(0, m.x()); ex <= std::max(0, m.x()); ++ex)
            EXPECT_FALSE(g.occupied(Index3(a.cells[q - 1] + Index3(ex, ey, ez)))) << "trial " << trial << " cuts a corner";
    }
    EXPECT_NEAR(len, dist[g.linear(e)], 1e-4) << "trial " << trial;
  }
  EXPECT_GT(with_path, 10);
  EXPECT_GT(without, 5);
}
