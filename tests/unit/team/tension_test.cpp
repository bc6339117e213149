// Tension stage (seed Section 3.3): (3.21), safe flight sectors and Algorithm 6, the SOCP of
// Problem 3 (constraints satisfied, equal to a dense KKT solve when no inequality is active),
// and the status of each failing stage.
#include <gtest/gtest.h>

#include <cmath>

#include "slung/core/error.hpp"
#include "slung/map/point_map.hpp"
#include "slung/sim/disturbance.hpp"
#include "slung/team/tension.hpp"
#include "support/test_support.hpp"

using namespace slung;
using namespace slung::team;
using bernstein::PiecewiseBernstein;
using bernstein::PiecewiseLayout;

namespace {

// Degree-11 Bernstein curve on [0, tf] whose first/last six control points coincide: at rest
// (derivatives 1..5 zero) at both ends. Re-expressed exactly on n_B segments.
PiecewiseBernstein smooth_load(const Vec3& a, const Vec3& b, int segments = 15, double seg_T = 1.0,
                               const Vec3& bump = Vec3::Zero()) {
  const int d = 11;
  std::vector<Vec3> g(d + 1);
  for (int j = 0; j <= d; ++j) g[j] = j <= 5 ? a : b;
  g[5] += bump;  // breaks "at rest" only in derivative 5 at the start... keep zero by default
  g[6] += bump;
  auto eval = [&](double u) {
    std::vector<Vec3> c = g;
    for (int r = 1; r <= d; ++r)
      for (int j = 0; j <= d - r; ++j) c[j] = (1 - u) * c[j] + u * c[j + 1];
    return c[0];
  };
  PiecewiseLayout lay;
  lay.segments = segments;
  lay.degree = d;
  lay.segment_duration = seg_T;
  Eigen::MatrixXd B(d + 1, d + 1);
  for (int r = 0; r <= d; ++r) B.row(r) = bernstein::basis(d, static_cast<double>(r) / d).transpose();
  const Eigen::MatrixXd Binv = B.inverse();
  Eigen::MatrixXd cp(lay.coeffs_per_axis(), 3);
  for (int k = 0; k < segments; ++k) {
    Eigen::MatrixXd vals(d + 1, 3);
    for (int r = 0; r <= d; ++r) vals.row(r) = eval((k + static_cast<double>(r) / d) / segments).transpose();
    cp.middleRows(lay.index(k, 0), d + 1) = Binv * vals;
  }
  return PiecewiseBernstein(lay, cp);
}

TeamBounds bounds_for(int n, double mL, double g, double l, double sep) {
  // Same formulas as team_bounds() (docs/team_load.md), so this test does not depend on team-A's
  // implementation.
  TeamBounds b;
  b.vehicles = n;
  b.beta_min = M_PI / 4;
  const double R = sep / (2 * std::sin(M_PI / n));
  b.hover_radius = R;
  b.beta_max = std::acos(R / l);
  b.tension_min = mL * g / (n * std::sin(b.beta_max));
  b.tension_max = mL * g / (n * std::sin(b.beta_min));
  return b;
}

TensionInput make_input(int n, const Vec3& a, const Vec3& b, std::vector<Obstacle> obstacles = {}) {
  TensionInput in;
  in.vehicles = n;
  in.load = smooth_load(a, b);
  in.bounds = bounds_for(n, in.load_mass, in.gravity, in.cable_length, in.min_separation);
  const double el = formation_elevation(in.bounds, in.load_mass, in.gravity);
  in.start_tension = formation_tensions(n, in.load_mass, in.gravity, el, 0.0);
  in.goal_tension = in.start_tension;
  in.obstacles = std::move(obstacles);
  return in;
}

using slung::test_support::cylinder;

TensionSettings fast_settings() {
  TensionSettings st;
  st.samples = 4000;
  return st;
}

// Dense independent check of a tension plan: the exact geometry every 0.01 s.
struct DenseReport {
  double min_sep = 1e9, min_T = 1e9, max_T = 0, min_clear = 1e9, min_elev = 10, load_eq = 0;
};
DenseReport dense_check(const TensionInput& in, const TensionResult& r) {
  DenseReport rep;
  const double tf = in.load.duration();
  for (double t = 0; t <= tf + 1e-9; t += 0.01) {
    const Vec3 xL = in.load.evaluate3(t);
    std::vector<Vec3> x;
    Vec3 sum = Vec3::Zero();
    for (int i = 0; i < in.vehicles; ++i) {
      const Vec3 T = r.tensions[i].evaluate3(t);
      sum += T;
      rep.min_T = std::min(rep.min_T, T.norm());
      rep.max_T = std::max(rep.max_T, T.norm());
      rep.min_elev = std::min(rep.min_elev, std::asin(T.z() / T.norm()));
      x.push_back(xL + in.cable_length * T.normalized());
      for (const auto& ob : in.obstacles) {
        const Vec3 c(ob.center.x(), ob.center.y(), x.back().z());
        rep.min_clear = std::min(rep.min_clear, (x.back() - c).norm() - ob.radius - in.vehicle_radius);
      }
    }
    for (std::size_t i = 0; i < x.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) rep.min_sep = std::min(rep.min_sep, (x[i] - x[j]).norm());
    const Vec3 acc = in.load.evaluate3(t, 2);
    rep.load_eq = std::max(rep.load_eq, (sum - in.load_mass * (acc + in.gravity * Vec3::UnitZ())).norm());
  }
  return rep;
}

}  // namespace

TEST(Tension, FirstTensionControlPointsFollowLoadEquation) {
  const auto load = smooth_load(Vec3(0, 0, 1), Vec3(4, 1, 1.5), 4, 1.0);
  PiecewiseLayout lay;
  lay.segments = 4;
  lay.degree = 7;
  Eigen::MatrixXd c2 = Eigen::MatrixXd::Random(lay.coeffs_per_axis(), 3);
  Eigen::MatrixXd c3 = Eigen::MatrixXd::Random(lay.coeffs_per_axis(), 3);
  const PiecewiseBernstein T2(lay, c2), T3(lay, c3);
  for (int k = 0; k < 4; ++k) {
    const Eigen::MatrixXd sum = T2.segment_control_points(k) + T3.segment_control_points(k);
    const Eigen::MatrixXd c1 = first_tension_control_points(load.segment_control_points(k), sum, 0.976, 9.81, 1.0);
    ASSERT_EQ(c1.rows(), 10);  // degree max(d_L - 2, d_T) = 9
    for (double tau : {0.0, 0.3, 0.77, 0.95}) {  // tau = 1 would evaluate the next (discontinuous) segment
      Vec3 T1;
      for (int a = 0; a < 3; ++a) T1[a] = bernstein::evaluate(c1.col(a), tau);
      const double t = k + tau;
      const Vec3 expect = 0.976 * (load.evaluate3(t, 2) + 9.81 * Vec3::UnitZ()) - T2.evaluate3(t) - T3.evaluate3(t);
      EXPECT_NEAR((T1 - expect).norm(), 0.0, 1e-9);
    }
  }
}

TEST(Tension, FormationIsBalancedAndWithinBounds) {
  for (int n : {3, 4, 5}) {
    const auto b = bounds_for(n, 0.976, 9.81, 1.0, 0.6);
    const double el = formation_elevation(b, 0.976, 9.81);
    const auto T = formation_tensions(n, 0.976, 9.81, el, 0.3);
    Vec3 sum = Vec3::Zero();
    for (const auto& t : T) {
      sum += t;
      EXPECT_GE(t.norm(), b.tension_min);
      EXPECT_LE(t.norm(), b.tension_max);
    }
    EXPECT_NEAR((sum - 0.976 * 9.81 * Vec3::UnitZ()).norm(), 0.0, 1e-12);
    // adjacent vehicles at least min_separation apart
    const Vec3 x0 = T[0].normalized(), x1 = T[1].normalized();
    EXPECT_GE((x0 - x1).norm(), 0.6);
  }
}

TEST(Tension, SectorExpansionAvoidsObstacleAndIsConvex) {
  // A wall of obstacle points on the +x side of the load at 0.6 m: the sector must shrink there
  // and stay wide on the -x side.
  TensionInput in = make_input(3, Vec3(0, 0, 1), Vec3(0, 0, 1));
  std::vector<Vec3> pts;
  for (double y = -1.5; y <= 1.5; y += 0.05)
    for (double z = 0.0; z <= 2.5; z += 0.05) pts.emplace_back(0.6, y, z);
  TensionSettings st;
  const auto ob = relative_obstacles(pts, in.load, 0.0, 1.0, in, st);
  ASSERT_FALSE(ob.direction.empty());
  SafeFlightSector s;
  ASSERT_TRUE(build_safe_flight_sector(ob, 8, M_PI / 4, st.sector_dbeta, s));
  EXPECT_TRUE(s.convex());
  EXPECT_TRUE(sector_free(s, ob));
  EXPECT_TRUE(s.contains(Vec3::UnitZ()));
  // vertex 0 points to +x (toward the wall), vertex 4 to -x
  EXPECT_GT(s.beta[0], s.beta[4] + 0.3);
  EXPECT_NEAR(s.beta[4], M_PI / 4, 1e-9);  // fully expanded on the free side
  // every direction inside the sector keeps the vehicle sphere off the wall
  for (int a = 0; a < 72; ++a)
    for (int e = 0; e < 30; ++e) {
      const double az = 2 * M_PI * a / 72, el = M_PI / 4 + (M_PI / 4) * e / 30;
      const Vec3 u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      if (!s.contains(u)) continue;
      EXPECT_LT(in.cable_length * u.x() + in.vehicle_radius, 0.6 + 1e-9);
    }
}

// Algorithm 6's sector on random obstacle caps: no direction inside it comes within a cap's
// angular radius of the cap's direction (checked with acos, independently of the wedge test's
// sines and cosines).
TEST(Tension, SectorsFromRandomCapsLeaveEveryCapOut) {
  sim::Rng rng(23);
  auto unit = [&](double zmin) {
    Vec3 v;
    do v = Vec3(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    while (v.norm() < 0.1 || v.norm() > 1.0 || v.normalized().z() < zmin);
    return Vec3(v.normalized());
  };
  TensionSettings st;
  int built = 0, inside = 0;
  for (int trial = 0; trial < 150; ++trial) {
    SectorObstacles ob;
    const int m = 1 + static_cast<int>(rng.uniform() * 40);
    for (int j = 0; j < m; ++j) {
      ob.direction.push_back(unit(-0.3));
      ob.angle.push_back(0.02 + 0.3 * rng.uniform());
    }
    SafeFlightSector s;
    if (!build_safe_flight_sector(ob, 8, M_PI / 6, st.sector_dbeta, s)) continue;
    ++built;
    ASSERT_TRUE(sector_free(s, ob)) << "trial " << trial;
    for (int q = 0; q < 400; ++q) {
      const Vec3 u = unit(0.0);
      if (!s.contains(u)) continue;
      ++inside;
      for (int j = 0; j < m; ++j)
        EXPECT_GE(std::acos(std::clamp(u.dot(ob.direction[j]), -1.0, 1.0)), ob.angle[j] - 1e-9)
            << "trial " << trial << " cap " << j;
    }
  }
  EXPECT_GT(built, 50);
  EXPECT_GT(inside, 1000);
}

// The free cone (per-vehicle sector grown around a reference direction): on random obstacle caps,
// no direction inside it comes closer to an obstacle direction than its angular radius, and the
// reference direction is inside whenever it is clear of every cap.
TEST(Tension, FreeConeExcludesEveryCapAndKeepsAClearReference) {
  sim::Rng rng(7);
  auto unit = [&]() {
    Vec3 v;
    do v = Vec3(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    while (v.norm() < 0.1 || v.norm() > 1.0);
    return Vec3(v.normalized());
  };
  int clear_cases = 0, built = 0;
  for (int trial = 0; trial < 200; ++trial) {
    SectorObstacles ob;
    const int m = 1 + static_cast<int>(rng.uniform() * 300);
    for (int j = 0; j < m; ++j) {
      ob.direction.push_back(unit());
      ob.angle.push_back(0.02 + 0.4 * rng.uniform());
    }
    const Vec3 e = unit();
    std::vector<Vec3> h;
    if (!free_cone(ob, e, 1000, h)) continue;
    ++built;
    bool clear = true;
    for (int j = 0; j < m; ++j) clear = clear && std::acos(std::clamp(e.dot(ob.direction[j]), -1.0, 1.0)) > ob.angle[j];
    if (clear) {
      ++clear_cases;
      for (const auto& n : h) EXPECT_GT(n.dot(e), 0.0) << "trial " << trial;
    }
    for (int s = 0; s < 2000; ++s) {
      const Vec3 q = unit();
      bool inside = true;
      for (const auto& n : h) inside = inside && n.dot(q) >= 0.0;
      if (!inside) continue;
      for (int j = 0; j < m; ++j)
        ASSERT_GE(std::acos(std::clamp(q.dot(ob.direction[j]), -1.0, 1.0)), ob.angle[j] - 1e-9) << "trial " << trial;
    }
  }
  EXPECT_EQ(built, 200);
  EXPECT_GT(clear_cases, 20);
  // too many planes needed: the candidate is refused, not truncated
  SectorObstacles ring;
  for (int a = 0; a < 64; ++a) {
    ring.direction.push_back(Vec3(std::cos(2 * M_PI * a / 64), std::sin(2 * M_PI * a / 64), 0.3).normalized());
    ring.angle.push_back(0.05);
  }
  std::vector<Vec3> h;
  EXPECT_FALSE(free_cone(ring, Vec3::UnitZ(), 2, h));
  EXPECT_TRUE(free_cone(ring, Vec3::UnitZ(), 64, h));
}

TEST(Tension, Algorithm6RemovesReflexVertices) {
  SafeFlightSector s;
  for (int g = 0; g < 8; ++g) {
    s.alpha.push_back(2 * M_PI * g / 8);
    s.beta.push_back(g == 2 ? 1.3 : 0.8);  // vertex 2 dented inward
  }
  make_sector_convex(s, 0.02);
  EXPECT_TRUE(s.convex());
  EXPECT_NEAR(s.beta[2], 1.3, 1e-12);  // the dented vertex is kept, its neighbours shrink
  EXPECT_GT(s.beta[1], 0.8);
  EXPECT_GT(s.beta[3], 0.8);
  for (int g : {0, 4, 5, 6, 7}) EXPECT_GE(s.beta[g], 0.8 - 1e-12);
}

// The safe flight sectors keep a map's balls clear, not only their centres (docs/maps.md): a beam
// of map points (balls of 0.15 m, more than the sectors' margins) above and beside the load path,
// which limits the sectors there; every direction inside every sector keeps the vehicle sphere and
// the cable off every ball at the sector's times (with the balls taken as points, directions
// inside reach 0.04 m into them).
TEST(Tension, SectorsKeepTheMapsBallsClear) {
  TensionInput in = make_input(3, Vec3(0, 0, 1), Vec3(4, 0, 1));
  std::vector<Vec3> beam;
  for (double x = 1.5; x <= 2.5; x += 0.05) beam.emplace_back(x, 0.5, 1.9);  // 61 deg up, to the side
  const double rb = 0.15;
  in.map = std::make_shared<map::PointMap>(beam, rb, "beam", "point_cloud");
  TensionSettings st = fast_settings();
  const auto r = plan_tensions(in, st);
  ASSERT_FALSE(r.sectors.empty()) << r.message;
  int checked = 0, capped = 0;
  double worst = 1e9;
  for (const auto& sec : r.sectors) {
    if (sec.free_space) continue;
    ++capped;
    for (int ts = 0; ts <= 4; ++ts) {
      const Vec3 xL = in.load.evaluate3(sec.t0 + (sec.t1 - sec.t0) * ts / 4);
      for (int a = 0; a < 72; ++a)
        for (int e = 0; e <= 30; ++e) {
          const double az = 2 * M_PI * a / 72, el = M_PI / 6 + (M_PI / 3) * e / 30;
          const Vec3 u(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
          if (!sec.contains(u)) continue;
          ++checked;
          const Vec3 xv = xL + in.cable_length * u;
          for (const Vec3& p : beam) {
            worst = std::min(worst, (xv - p).norm() - in.vehicle_radius - rb);
            const double s = std::clamp((p - xL).dot(u) / in.cable_length, 0.0, 1.0);
            worst = std::min(worst, (xL + s * in.cable_length * u - p).norm() - in.cable_radius - rb);
          }
        }
    }
  }
  EXPECT_GT(capped, 0) << "the beam is within reach of the team";
  EXPECT_GT(checked, 1000);
  EXPECT_GE(worst, 0.0) << "a direction inside a sector reaches into a ball";
}

TEST(Tension, SolvesWithObstaclesForThreeFourFiveVehicles) {
  for (int n : {3, 4, 5})
    for (bool cones : {false, true}) {
    // the 5-vehicle formation is wider (fixed by min_separation), so its obstacles stand further out
    const double y = n == 5 ? 1.6 : 1.25;
    auto in = make_input(n, Vec3(0, 0, 1), Vec3(10, 0, 1), {cylinder(5, y, 0.4), cylinder(7, -y - 0.05, 0.4)});
    TensionSettings st = fast_settings();
    st.separation_cones = cones;
    const auto r = plan_tensions(in, st);
    ASSERT_EQ(r.status, Status::Solved) << "n " << n << ": " << r.message;
    ASSERT_EQ(static_cast<int>(r.tensions.size()), n);
    const auto surface = obstacle_surface_points(in.obstacles, st.point_spacing, -1.0, 4.0);
    const int P = st.sector_pieces;
    EXPECT_EQ(static_cast<int>(r.sectors.size()), 15 * P);
    EXPECT_EQ(static_cast<int>(r.relative.size()), 15 * n * (n - 1) / 2 * st.relative_pieces);
    // constraints on the control points (convex hull property)
    const double tol = 1e-5;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 15; ++k) {
        const Eigen::MatrixXd c = r.tensions[i].segment_control_points(k);
        for (int j = 0; j < c.rows(); ++j) EXPECT_LE(Vec3(c.row(j).transpose()).norm(), in.bounds.tension_max + tol);
        // each part's control points (de Casteljau) in that part's free (star-shaped) sector or,
        // where the free cone was used, clear of every obstacle cap of the part
        for (int q = 0; q < P; ++q) {
          const auto& sec = r.sectors[static_cast<std::size_t>(k * P + q)];
          EXPECT_EQ(sec.segment, k);
          if (sec.free_space) continue;
          const Eigen::MatrixXd cq =
              bernstein::subdivision_matrix(static_cast<int>(c.rows()) - 1, double(q) / P, double(q + 1) / P) * c;
          const auto caps = relative_obstacles(surface, in.load, sec.t0, sec.t1, in, st);
          for (int j = 0; j < cq.rows(); ++j) {
            const Vec3 d = Vec3(cq.row(j).transpose()).normalized();
            if (sec.star_contains(d, -tol)) continue;
            for (std::size_t m = 0; m < caps.direction.size(); ++m)
              EXPECT_GE(std::acos(std::clamp(d.dot(caps.direction[m]), -1.0, 1.0)), caps.angle[m] - tol) << i << " " << k;
          }
        }
      }
    for (const auto& rs : r.relative) {
      const Eigen::MatrixXd ca = r.tensions[rs.a].segment_control_points(rs.segment);
      const Eigen::MatrixXd cb = r.tensions[rs.b].segment_control_points(rs.segment);
      for (int j = 0; j < ca.rows(); ++j) {
        const Vec3 p = ca.row(j).transpose();
        EXPECT_GE(rs.normal.dot(p) + tol, rs.sine * p.norm());
      }
      for (int j = 0; j < cb.rows(); ++j) {
        const Vec3 p = cb.row(j).transpose();
        EXPECT_GE(-rs.normal.dot(p) + tol, rs.sine * p.norm());
      }
    }
    // boundary: formation at rest
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR((r.tensions[i].evaluate3(0.0) - in.start_tension[i]).norm(), 0.0, 1e-6);
      EXPECT_NEAR((r.tensions[i].evaluate3(15.0) - in.goal_tension[i]).norm(), 0.0, 1e-6);
      EXPECT_NEAR(r.tensions[i].evaluate3(0.0, 1).norm(), 0.0, 1e-6);
    }
    // dense independent check of the continuous histories
    const auto rep = dense_check(in, r);
    EXPECT_GE(rep.min_sep, in.min_separation) << n;
    EXPECT_GE(rep.min_T, in.bounds.tension_min - 1e-6) << n;
    EXPECT_LE(rep.max_T, in.bounds.tension_max + 1e-6) << n;
    EXPECT_GE(rep.min_clear, 0.0) << n;
    EXPECT_LT(rep.load_eq, 1e-8) << n;
    std::printf("n=%d sampling %.1f ms sectors %.1f ms socp %.1f ms (%d iter) min sep %.3f clear %.3f T [%.2f, %.2f]\n",
                n, r.timing.sampling_ms, r.timing.sectors_ms, r.timing.socp_ms, r.socp.iterations, rep.min_sep,
                rep.min_clear, rep.min_T, rep.max_T);
    }
}

// Lazy rows (docs/team_tension.md): Problem 3 with the rows the reference keeps left out, and with
// every lazy-capable row left out at first (each violated one added back round by round), gives
// the same optimum as the problem with every row; the rounds really ran in the second case.
TEST(Tension, LazyRowsGiveTheFullProblemsOptimum) {
  for (int n : {3, 4})
    for (RelativeSectorForm form : {RelativeSectorForm::Planes, RelativeSectorForm::Sphere}) {
      if (n == 4 && form == RelativeSectorForm::Sphere) continue;  // the seed's form is for three
      auto in = make_input(n, Vec3(0, 0, 1), Vec3(10, 0, 1), {cylinder(5, 1.25, 0.4), cylinder(7, -1.3, 0.4)});
      TensionSettings st = fast_settings();
      st.relative_form = form;
      st.lazy_sector_rows = false;
      const auto full = plan_tensions(in, st);
      ASSERT_EQ(full.status, Status::Solved) << n << ": " << full.message;
      st.lazy_sector_rows = true;
      const auto lazy = plan_tensions(in, st);
      st.lazy_sector_margin = -2.0;   // every plane left out (margins are >= -1)
      st.lazy_relative_margin = -2.0; // every relative-sector row too
      st.lazy_bound_margin = -1e6;    // every bound left out
      st.lazy_max_rounds = 100;
      const auto none = plan_tensions(in, st);
      for (const TensionResult* r : {&lazy, &none}) {
        ASSERT_EQ(r->status, Status::Solved) << n << ": " << r->message;
        EXPECT_LT(r->sector_rows_kept, r->sector_rows) << n;
        // the same optimum within the solver's tolerance: the objective (which carries the proximal
        // term's constant) to its relative gap, the control points to 1e-3 N
        EXPECT_NEAR(r->socp.objective, full.socp.objective, 10 * st.socp.tol_gap_rel * std::abs(full.socp.objective)) << n;
        double diff = 0.0;
        for (int i = 0; i < n; ++i)
          diff = std::max(diff, (r->tensions[i].control_points() - full.tensions[i].control_points()).cwiseAbs().maxCoeff());
        EXPECT_LT(diff, 1e-3) << n << ": control points differ by " << diff << " N";
        const auto rep = dense_check(in, *r);
        EXPECT_GE(rep.min_sep, in.min_separation) << n;
        EXPECT_GE(rep.min_T, in.bounds.tension_min - 1e-6) << n;
        EXPECT_LE(rep.max_T, in.bounds.tension_max + 1e-6) << n;
        EXPECT_GE(rep.min_clear, 0.0) << n;
      }
      // three vehicles: the equalities' optimum already keeps every row here (no round needed);
      // four: rows are active and the rounds add them back
      if (n == 4) {
        EXPECT_GT(none.lazy_rounds, 0);
      }
      EXPECT_LT(none.lazy_rounds, 100) << n << ": the rounds did not converge (every row imposed at the end)";
      std::printf("n=%d %s: rows %d, kept %d (reference margins) / %d (from none, %d rounds)\n", n,
                  form == RelativeSectorForm::Sphere ? "sphere" : "planes", full.sector_rows, lazy.sector_rows_kept,
                  none.sector_rows_kept, none.lazy_rounds);
    }
}

// The seed's relative safe flight sectors (3.27)-(3.31): T_a - T_b outside the sphere of radius
// delta_RSFS, linearized along h. The sphere must contain every relative tension of a colliding
// pair (angle < theta_sep, magnitudes in the SOCP's bounds); the solution satisfies the half-spaces
// on the control points at the common degree, and the continuous histories keep the separation.
TEST(Tension, SeedRelativeSectorsForThreeVehicles) {
  auto in = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1), {cylinder(5, 1.25, 0.4), cylinder(7, -1.3, 0.4)});
  TensionSettings st = fast_settings();
  st.relative_form = RelativeSectorForm::Sphere;
  const auto r = plan_tensions(in, st);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const double delta = r.relative_sphere_radius;
  ASSERT_GT(delta, 0.0);
  // sphere encloses the collision set
  const double lo = in.bounds.tension_min * (1 + st.tension_margin), hi = in.bounds.tension_max * (1 - st.tension_margin);
  std::uint64_t z = 12345;
  auto uni = [&]() { z = z * 6364136223846793005ull + 1442695040888963407ull; return (z >> 11) * 0x1.0p-53; };
  double worst = 0.0;
  for (int q = 0; q < 20000; ++q) {
    const double a = lo + (hi - lo) * uni(), b = lo + (hi - lo) * uni(), phi = r.separation_angle * uni();
    worst = std::max(worst, std::sqrt(a * a + b * b - 2 * a * b * std::cos(phi)));
  }
  EXPECT_LE(worst, delta + 1e-12);
  EXPECT_GT(worst, 0.97 * delta);  // and is not much larger than it needs to be
  ASSERT_EQ(static_cast<int>(r.relative.size()), 15 * 3);
  const double tol = 1e-5;
  for (const auto& rs : r.relative) {
    EXPECT_TRUE(rs.sphere);
    EXPECT_DOUBLE_EQ(rs.delta, delta);
    Eigen::MatrixXd ca = r.tensions[rs.a].segment_control_points(rs.segment);
    Eigen::MatrixXd cb = r.tensions[rs.b].segment_control_points(rs.segment);
    const int da = static_cast<int>(ca.rows()) - 1, db = static_cast<int>(cb.rows()) - 1;
    if (da < db) ca = bernstein::elevation_matrix(da, db - da) * ca;
    if (db < da) cb = bernstein::elevation_matrix(db, da - db) * cb;
    for (int j = 0; j < ca.rows(); ++j) EXPECT_GE(rs.normal.dot((ca.row(j) - cb.row(j)).transpose()) + tol, delta);
  }
  const auto rep = dense_check(in, r);
  EXPECT_GE(rep.min_sep, in.min_separation);
  EXPECT_GE(rep.min_T, in.bounds.tension_min - 1e-6);
  EXPECT_LE(rep.max_T, in.bounds.tension_max + 1e-6);
  EXPECT_GE(rep.min_clear, 0.0);
}

// With no obstacle and loose bounds no inequality is active: Problem 3 must equal the
// equality-constrained QP min 1/2 sum c' H c s.t. boundary + continuity, solved by a dense KKT
// system (a second, independent formulation).
TEST(Tension, SocpEqualsKktWhenInequalitiesInactive) {
  const int n = 3;
  auto in = make_input(n, Vec3(0, 0, 1), Vec3(3, 0, 1));
  in.min_separation = 0.3;
  in.bounds.tension_max *= 3.0;
  in.bounds.tension_min *= 0.3;
  in.bounds.beta_min = 0.3;
  // start and goal formations rotated by 20 deg: a non-trivial interpolation
  const double el = formation_elevation(bounds_for(n, in.load_mass, in.gravity, 1.0, 0.6), in.load_mass, in.gravity);
  in.start_tension = formation_tensions(n, in.load_mass, in.gravity, el, 0.0);
  in.goal_tension = formation_tensions(n, in.load_mass, in.gravity, el, 0.35);
  TensionSettings st = fast_settings();
  st.samples = 500;
  const auto r = plan_tensions(in, st);
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  PiecewiseLayout lay;
  lay.segments = 15;
  lay.degree = 7;
  const int N = lay.coeffs_per_axis();
  const Eigen::MatrixXd H = Eigen::MatrixXd(bernstein::cost_hessian(lay, 4));
  const auto cont = bernstein::continuity_constraints(lay, 3);
  double J_kkt = 0.0, J_socp = 0.0;
  for (int i = 1; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::VectorXd s0 = Eigen::VectorXd::Zero(4), s1 = Eigen::VectorXd::Zero(4);
      s0(0) = in.start_tension[i](a);
      s1(0) = in.goal_tension[i](a);
      const auto all = bernstein::stack(bernstein::boundary_constraints(lay, s0, s1), cont);
      const Eigen::MatrixXd A = Eigen::MatrixXd(all.A);
      const int m = static_cast<int>(A.rows());
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + m, N + m);
      K.topLeftCorner(N, N) = H;
      K.topRightCorner(N, m) = A.transpose();
      K.bottomLeftCorner(m, N) = A;
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(N + m);
      rhs.tail(m) = all.b;
      const Eigen::VectorXd c = K.fullPivLu().solve(rhs).head(N);
      const Eigen::VectorXd got = r.tensions[i].control_points().col(a);
      J_kkt += 0.5 * c.dot(H * c);
      J_socp += 0.5 * got.dot(H * got);
      EXPECT_LT((got - c).cwiseAbs().maxCoeff(), 2e-4 * (1 + c.cwiseAbs().maxCoeff())) << "vehicle " << i << " axis " << a;
    }
  EXPECT_NEAR(J_socp, J_kkt, 1e-3 * J_kkt);
  // r.cost is the cost of the returned tensions. The sum cancels (terms ~1e4 N^2 s^-7 for a
  // result ~1e-4), so a dense and a sparse evaluation agree to ~1e-5 only under other
  // optimization levels (the -O1 sanitizer build).
  EXPECT_NEAR(J_socp, r.cost, 1e-4 * r.cost + 1e-15);
}

TEST(Tension, FailingStagesReportTheirStatus) {
  {  // obstacle right above the load: no sector
    Obstacle roof;
    roof.shape = Obstacle::Shape::Box;
    roof.min = Vec3(4, -2, 1.6);
    roof.max = Vec3(6, 2, 2.5);
    auto in = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1), {roof});
    const auto r = plan_tensions(in, fast_settings());
    EXPECT_EQ(r.status, Status::Infeasible);
    EXPECT_EQ(r.failed_stage, TensionStage::Sectors);
    EXPECT_STREQ(to_string(r.failed_stage), "tension_sectors");
  }
  {  // tension bounds that the formation itself violates: the SOCP is infeasible
    auto in = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1));
    in.bounds.tension_max = 0.9 * in.start_tension[0].norm();
    in.bounds.tension_min = 0.5 * in.bounds.tension_max;
    const auto r = plan_tensions(in, fast_settings());
    EXPECT_NE(r.status, Status::Solved);
    EXPECT_EQ(r.failed_stage, TensionStage::Socp);
  }
  {  // no collision-free sample and a feasible initialization required
    auto in = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1));
    in.min_separation = 1.9;  // cannot be met by the formation
    TensionSettings st = fast_settings();
    st.require_feasible_initialization = true;
    const auto r = plan_tensions(in, st);
    EXPECT_EQ(r.status, Status::Infeasible);
    EXPECT_EQ(r.failed_stage, TensionStage::Sampling);
  }
}

TEST(Tension, RejectsBadInput) {
  auto in = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1));
  in.start_tension.pop_back();
  try {
    plan_tensions(in);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "tension.boundary");
  }
  auto in2 = make_input(3, Vec3(0, 0, 1), Vec3(10, 0, 1));
  in2.vehicles = 1;
  EXPECT_THROW(plan_tensions(in2), InvalidInput);
}

namespace slung::team {
namespace {

// Found by the property harness (#12): an ellipsoid 10^6 m tall beside the path sampled
// 10^14 surface points (a plan that never returned under any --time-limit). Only the latitudes in
// the flight slab and the part within reach of the path are sampled now, and a part that still
// needs too many points is an error naming the obstacle.
TEST(TensionSurface, HugeObstaclesSampleOnlyTheirPartNearThePath) {
  Obstacle tall;
  tall.shape = Obstacle::Shape::Ellipsoid;
  tall.center = Vec3(2, 2, 1);
  tall.semi_axes = Vec3(0.6, 0.5, 1e6);
  const Eigen::Vector2d lo(-5, -5), hi(5, 5);
  const auto a = obstacle_surface_points({tall}, 0.1, 0.5, 3.0, lo, hi);
  EXPECT_GT(a.size(), 10u);
  EXPECT_LT(a.size(), 100000u);
  for (const Vec3& p : a) EXPECT_TRUE(p.z() >= 0.5 && p.z() <= 3.0);
  Obstacle wide;  // a box 2000 km wide: cut to the region near the path
  wide.shape = Obstacle::Shape::Box;
  wide.min = Vec3(-1e6, 3, 0);
  wide.max = Vec3(1e6, 4, 3);
  const auto b = obstacle_surface_points({wide}, 0.1, 0.5, 3.0, lo, hi);
  EXPECT_GT(b.size(), 100u);
  for (const Vec3& p : b) EXPECT_TRUE(p.x() >= -5 - 1e-9 && p.x() <= 5 + 1e-9);
  Obstacle plate = tall;  // a flat ellipsoid 2000 km wide inside the slab: too many points
  plate.semi_axes = Vec3(1e6, 1e6, 0.2);
  plate.center = Vec3(0, 0, 2.6);
  try {
    obstacle_surface_points({wide, plate}, 0.1, 0.5, 3.0, lo, hi);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "obstacles[1]") << e.what();
  }
  Obstacle far = tall;  // outside the region: nothing
  far.center = Vec3(100, 0, 1);
  EXPECT_TRUE(obstacle_surface_points({far}, 0.1, 0.5, 3.0, lo, hi).empty());
}

}  // namespace
}  // namespace slung::team
