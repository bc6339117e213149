// Load trajectory of the team planner, seed Section 3.2 / Problem 2. Conventions and
// derivations: docs/team_load.md; API: include/slung/team/load_trajectory.hpp.
#include "slung/team/load_trajectory.hpp"
#include "slung/core/timing.hpp"
#include "slung/core/settings_table.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/core/parallel.hpp"
#include "slung/core/random.hpp"

namespace slung::team {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Trip = Eigen::Triplet<double>;
using Clock = std::chrono::steady_clock;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;


void validate(const Scenario& sc, const LoadPlannerSettings& s) {
  const auto& tp = sc.team_planner;
  settings::validate(tp);
  if (s.degree < 1 || s.degree > 30) throw InvalidInput("team_planner.load.degree", "must be in [1, 30]");
  if (s.cost_order < 1 || s.cost_order > s.degree)
    throw InvalidInput("team_planner.load.cost_order", "must be in [1, degree]");
  if (s.continuity_order < 0 || s.continuity_order >= s.degree)
    throw InvalidInput("team_planner.load.continuity_order", "must be in [0, degree)");
  if (s.boundary_order < 0 || 2 * (s.boundary_order + 1) > s.degree + 1)
    throw InvalidInput("team_planner.load.boundary_order", "needs 2 (order + 1) <= degree + 1");
  if (!(s.waypoint_weight > 0.0)) throw InvalidInput("team_planner.load.waypoint_weight", "must be > 0");
  if (!(s.check_dt > 0.0)) throw InvalidInput("team_planner.load.check_dt", "must be > 0");
  if (!(s.c_distance >= 0.0)) throw InvalidInput("team_planner.load.c_distance", "must be >= 0");
  if (!sc.start_load.allFinite()) throw InvalidInput("start_load", "not finite");
  if (!sc.goal_load.allFinite()) throw InvalidInput("goal_load", "not finite");
}

/// Row-normalized triplets for "M c_k <= hi, -M c_k <= -lo" on one axis/segment block.
struct IneqBuilder {
  std::vector<Trip> t;
  std::vector<double> b;
  int rows = 0;
  void add(const Eigen::MatrixXd& M, int col0, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    add_split(M, static_cast<int>(M.cols()), {col0}, lo, hi);
  }
  /// A matrix whose column blocks of `width` columns start at cols[0], cols[1], ...
  void add_split(const Eigen::MatrixXd& M, int width, const std::vector<int>& cols, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi) {
    for (Eigen::Index r = 0; r < M.rows(); ++r) {
      const double s = 1.0 / std::max(M.row(r).cwiseAbs().maxCoeff(), 1e-300);
      for (int sign : {1, -1}) {
        const double bound = sign > 0 ? hi(r) : -lo(r);
        if (!std::isfinite(bound)) continue;
        for (Eigen::Index j = 0; j < M.cols(); ++j)
          if (M(r, j) != 0.0)
            t.emplace_back(rows, cols[static_cast<std::size_t>(j / width)] + static_cast<int>(j % width), sign * s * M(r, j));
        b.push_back(s * bound);
        ++rows;
      }
    }
  }
};

/// Soft-waypoint KKT system (3.15)-(3.17) solved once: c(x_W) = G x_W + F b_bnd for one axis.
struct SamplingKkt {
  Eigen::MatrixXd G;  // N x (n_B - 1)
  Eigen::MatrixXd F;  // N x n_bnd
};

SamplingKkt build_sampling_kkt(const bernstein::PiecewiseLayout& L, const Eigen::MatrixXd& Hs, double w,
                               int boundary_order, int continuity_order) {
  const int N = L.coeffs_per_axis();
  const int nw = L.segments - 1;
  const int nb = 2 * (boundary_order + 1);
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(boundary_order + 1);
  const auto bc = bernstein::boundary_constraints(L, zeros, zeros);
  const auto cc = bernstein::continuity_constraints(L, continuity_order);
  const auto all = bernstein::stack(bc, cc);
  Eigen::MatrixXd A = Eigen::MatrixXd(all.A);
  const int m = static_cast<int>(A.rows());
  Eigen::VectorXd rs(m);
  for (int r = 0; r < m; ++r) {
    rs(r) = 1.0 / A.row(r).cwiseAbs().maxCoeff();
    A.row(r) *= rs(r);
  }
  // M picks the joint control points c^k_{d} of segments k = 0 .. n_B-2 (seed (3.15)).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nw, N);
  for (int k = 0; k < nw; ++k) M(k, L.index(k, L.degree)) = 1.0;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + m, N + m);
  K.topLeftCorner(N, N) = Hs + w * M.transpose() * M;
  K.topRightCorner(N, m) = A.transpose();
  K.bottomLeftCorner(m, N) = A;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(N + m, nw + nb);
  rhs.topLeftCorner(N, nw) = w * M.transpose();
  for (int i = 0; i < nb; ++i) rhs(N + i, nw + i) = rs(i);  // boundary rows come first in `all`
  const Eigen::MatrixXd X = K.partialPivLu().solve(rhs);
  SamplingKkt out;
  out.G = X.topLeftCorner(N, nw);
  out.F = X.topRightCorner(N, nb);
  return out;
}

Eigen::VectorXd boundary_values(double start, double goal, int boundary_order) {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(2 * (boundary_order + 1));
  b(0) = start;
  b(boundary_order + 1) = goal;
  return b;
}

struct SampleBest {
  double cost = std::numeric_limits<double>::infinity();
  long index = -1;
  Eigen::MatrixXd xw;  // (n_B - 1) x 3
  long feasible = 0;
};


/// Box growth inside the free cells of the grid (safe flight corridor).
Corridor grow_corridor(const OccupancyGrid& g, Index3 lo, Index3 hi, int max_cells) {
  const Index3 lo0 = lo, hi0 = hi;
  bool changed = true;
  while (changed) {
    changed = false;
    for (int dir = 0; dir < 6; ++dir) {
      const int a = dir / 2;
      const bool up = dir % 2 == 0;
      Index3 slo = lo, shi = hi;
      if (up) {
        if (hi(a) - hi0(a) >= max_cells) continue;
        slo(a) = shi(a) = hi(a) + 1;
      } else {
        if (lo0(a) - lo(a) >= max_cells) continue;
        slo(a) = shi(a) = lo(a) - 1;
      }
      if (!g.in_bounds(slo) || !g.in_bounds(shi) || !g.box_free(slo, shi)) continue;
      if (up) hi(a) += 1; else lo(a) -= 1;
      changed = true;
    }
  }
  Corridor c;
  c.lower = g.cell_min(lo);
  c.upper = g.cell_max(hi);
  return c;
}

Vec3 closest_on_segment(const Vec3& p0, const Vec3& p1, const Vec3& x) {
  const Vec3 d = p1 - p0;
  const double dd = d.squaredNorm();
  const double u = dd > 0.0 ? std::clamp((x - p0).dot(d) / dd, 0.0, 1.0) : 0.0;
  return p0 + u * d;
}

}  // namespace

bool polytope_corridor(const OccupancyGrid& map, const Vec3& p0, const Vec3& p1, double extent, Corridor& out) {
  const double h = map.resolution();
  // the chord must not touch an occupied cell (sampled at h/4; the half-spaces verify it exactly)
  const int steps = std::max(1, static_cast<int>(std::ceil((p1 - p0).norm() / (0.25 * h))));
  for (int q = 0; q <= steps; ++q)
    if (map.occupied(Vec3(p0 + (p1 - p0) * (static_cast<double>(q) / steps)))) return false;
  const Vec3 lo = (p0.cwiseMin(p1).array() - extent).matrix().cwiseMax(map.lower());
  const Vec3 hi = (p0.cwiseMax(p1).array() + extent).matrix().cwiseMin(map.upper());
  const Index3 clo = map.cell_of(lo).cwiseMax(Index3::Zero());
  const Index3 chi = map.cell_of(hi).cwiseMin(map.dims() - Index3::Ones());
  // occupied cells with a free face neighbour (a convex set that contains a free point and
  // none of their cubes contains no occupied point), by distance of their centres to the chord
  std::vector<std::pair<double, Index3>> cand;
  static const int nb[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int z = clo.z(); z <= chi.z(); ++z)
    for (int y = clo.y(); y <= chi.y(); ++y)
      for (int x = clo.x(); x <= chi.x(); ++x) {
        const Index3 c(x, y, z);
        if (!map.occupied(c)) continue;
        bool boundary = false;
        for (const auto& o : nb) {
          const Index3 e(x + o[0], y + o[1], z + o[2]);
          if (map.in_bounds(e) && !map.occupied(e)) {
            boundary = true;
            break;
          }
        }
        if (!boundary) continue;
        const Vec3 ctr = map.center_of(c);
        cand.emplace_back((ctr - closest_on_segment(p0, p1, ctr)).squaredNorm(), c);
      }
  std::sort(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Corridor cor;
  cor.lower = lo;
  cor.upper = hi;
  const double half = 0.5 * h;
  for (const auto& [d2, c] : cand) {
    const Vec3 ctr = map.center_of(c);
    const Vec3 cmin = ctr.array() - half, cmax = ctr.array() + half;
    bool outside = false;  // the whole cube beyond an existing plane
    for (std::size_t r = 0; r < cor.normals.size() && !outside; ++r)
      outside = cor.normals[r].dot(ctr) - half * cor.normals[r].lpNorm<1>() >= cor.offsets[r] - 1e-12;
    if (outside) continue;
    // closest pair chord / cube by alternating projections
    Vec3 q = closest_on_segment(p0, p1, ctr), o = q.cwiseMax(cmin).cwiseMin(cmax);
    for (int it = 0; it < 16; ++it) {
      const Vec3 qn = closest_on_segment(p0, p1, o);
      const Vec3 on = qn.cwiseMax(cmin).cwiseMin(cmax);
      const bool done = (qn - q).squaredNorm() + (on - o).squaredNorm() < 1e-24;
      q = qn;
      o = on;
      if (done) break;
    }
    const Vec3 d = o - q;
    if (d.norm() < 1e-9) return false;
    const Vec3 n = d.normalized();
    const double b = n.dot(ctr) - half * n.lpNorm<1>();  // the cube's support: all of it is beyond
    if (n.dot(p0) > b - 1e-9 || n.dot(p1) > b - 1e-9) return false;
    cor.normals.push_back(n);
    cor.offsets.push_back(b);
  }
  out = std::move(cor);
  return true;
}

OccupancyGrid load_map(const Scenario& sc, const LoadPlannerSettings& s, bool fields) {
  MapSettings ms;
  ms.resolution = sc.team_planner.grid_resolution;
  ms.inflation = sc.load.radius + s.inflation_margin;
  ms.column_height = s.column_height < 0.0 ? sc.cable.length : s.column_height;
  OccupancyGrid g = OccupancyGrid::from_scenario(sc, ms);
  if (fields) {
    g.compute_distance_field(sc.team_planner.threads);
    g.compute_integral();
  }
  return g;
}

LoadTrajectoryResult plan_load_trajectory(const Scenario& sc, const LoadPlannerSettings& s) {
  validate(sc, s);
  const auto t0 = Clock::now();
  const OccupancyGrid map = load_map(sc, s);
  const double map_ms = ms_since(t0);
  LoadTrajectoryResult r = plan_load_trajectory(sc, map, s);
  r.timing.map_ms = map_ms;
  r.timing.total_ms += map_ms;
  return r;
}

OccupancyGrid team_room_map(const Scenario& sc, const OccupancyGrid& load_map, double extra) {
  return team_room_map(sc, load_map, load_map.horizontal_sq_distance(sc.world.has_bounds, sc.team_planner.threads),
                       extra);
}

OccupancyGrid team_room_map(const Scenario& sc, const OccupancyGrid& load_map, const std::vector<float>& horizontal_sq,
                            double extra, bool fields) {
  OccupancyGrid g = load_map;
  g.inflate_horizontally(horizontal_sq, extra);
  if (fields) {
    g.compute_distance_field(sc.team_planner.threads);
    g.compute_integral();
  }
  return g;
}

LoadTrajectoryResult plan_load_trajectory(const Scenario& sc, const OccupancyGrid& map_in,
                                          const LoadPlannerSettings& s) {
  validate(sc, s);
  const auto t_all = Clock::now();
  LoadTrajectoryResult res;
  res.bounds = team_bounds(sc, s.beta_min);
  const OccupancyGrid* mapp = &map_in;
  OccupancyGrid local;
  if (!map_in.has_distance_field() || !map_in.has_integral()) {
    local = map_in;
    if (!local.has_distance_field()) local.compute_distance_field();
    if (!local.has_integral()) local.compute_integral();
    mapp = &local;
  }
  const OccupancyGrid& map = *mapp;
  auto finish = [&](Status st, LoadStage stage, std::string msg) {
    res.status = st;
    res.failed_stage = stage;
    res.message = std::move(msg);
    res.timing.total_ms = ms_since(t_all);
    return res;
  };

  // ---- A* (seed Fig. 3.1(b)) -------------------------------------------------------------
  auto t = Clock::now();
  AStarSettings as;
  as.clearance_weight = s.astar_clearance_weight;
  as.clearance_distance = s.astar_clearance_distance;
  as.heuristic_weight = s.astar_heuristic_weight;
  const AStarResult path = astar(map, sc.start_load, sc.goal_load, as);
  res.timing.astar_ms = ms_since(t);
  if (!path.found())
    return finish(Status::Infeasible, LoadStage::AStarNoPath,
                  fmt::format("A* on the inflated grid: {}", to_string(path.status)));
  res.astar_path = path.path;

  // Time allocation: explicit values as given; `auto` from the A* path's length at the cruise
  // speed plus the time to speed up and slow down, in segments of 1 s (docs/team_load.md).
  double path_length = 0.0;
  for (std::size_t q = 1; q < path.path.size(); ++q) path_length += (path.path[q] - path.path[q - 1]).norm();
  const double duration = std::max(s.min_duration, path_length / s.cruise_speed + s.ramp_time);
  int nB = sc.team_planner.segments;
  double T = sc.team_planner.segment_duration;
  if (nB <= 0 && T <= 0.0) T = s.auto_segment_duration;
  if (nB <= 0) nB = std::max(s.min_segments, static_cast<int>(std::ceil(duration / T - 1e-9)));
  if (T <= 0.0) T = duration / nB;
  res.segments = nB;
  res.segment_duration = T;
  const int d = s.degree;
  const bernstein::PiecewiseLayout L{nB, d, T};
  const int N = L.coeffs_per_axis();
  const int nw = nB - 1;
  res.joints = resample_polyline(path.path, nB + 1);
  // Shortest grid paths graze the inflated obstacles; move each interior joint up the distance
  // field (one cell per step, only while the clearance grows) towards `joint_clearance`.
  if (s.joint_clearance > 0.0)
    for (int k = 1; k < nB; ++k) {
      Vec3& p = res.joints[static_cast<std::size_t>(k)];
      const double h = map.resolution();
      for (int it = 0; it < 4 * static_cast<int>(std::ceil(s.joint_clearance / h)); ++it) {
        const double d0 = map.distance(p);
        if (d0 >= s.joint_clearance) break;
        Vec3 grad;
        for (int a = 0; a < 3; ++a) {
          Vec3 e = Vec3::Zero();
          e(a) = h;
          grad(a) = map.distance(Vec3(p + e)) - map.distance(Vec3(p - e));
        }
        if (!s.sample_z) grad.z() = 0.0;
        if (grad.norm() < 1e-12) break;
        const Vec3 q = p + h * grad.normalized();
        if (map.distance(q) <= d0) break;
        p = q;
      }
    }

  // ---- Algorithm 4: sampling with soft waypoints ------------------------------------------
  t = Clock::now();
  const Eigen::MatrixXd H = Eigen::MatrixXd(bernstein::cost_hessian(L, s.cost_order));
  const double hscale = H.cwiseAbs().maxCoeff();
  const Eigen::MatrixXd Hs = H / hscale;  // conditioning; w is relative to this scaling
  const SamplingKkt kkt = build_sampling_kkt(L, Hs, s.waypoint_weight, s.boundary_order, s.continuity_order);
  // Evaluation at the collision-check instants (segment-local taus, end of the last segment
  // omitted: it is the goal).
  const int nchk = std::max(1, static_cast<int>(std::ceil(T / s.check_dt - 1e-9)));
  Eigen::MatrixXd Bc(nchk, d + 1);
  for (int i = 0; i < nchk; ++i) Bc.row(i) = bernstein::basis(d, static_cast<double>(i) / nchk).transpose();
  const int npts = nB * nchk;
  RowMat EG(npts, nw);
  Eigen::MatrixXd EF(npts, kkt.F.cols());
  for (int k = 0; k < nB; ++k) {
    EG.middleRows(k * nchk, nchk) = Bc * kkt.G.middleRows(L.index(k, 0), d + 1);
    EF.middleRows(k * nchk, nchk) = Bc * kkt.F.middleRows(L.index(k, 0), d + 1);
  }
  // Cost per axis: J/hscale = x'Qx + l_a'x + k_a  (c = G x + F b_a)
  const Eigen::MatrixXd HG = Hs * kkt.G;
  const Eigen::MatrixXd Q = kkt.G.transpose() * HG;
  Eigen::MatrixXd base(npts, 3);
  Eigen::MatrixXd lin(nw, 3);
  Eigen::Vector3d kconst;
  Eigen::MatrixXd bnd(kkt.F.cols(), 3);
  for (int a = 0; a < 3; ++a) {
    bnd.col(a) = boundary_values(sc.start_load(a), sc.goal_load(a), s.boundary_order);
    const Eigen::VectorXd c0 = kkt.F * bnd.col(a);
    base.col(a) = EF * bnd.col(a);
    lin.col(a) = 2.0 * HG.transpose() * c0;
    kconst(a) = c0.dot(Hs * c0);
  }
  Eigen::MatrixXd xinit(nw, 3);
  Eigen::VectorXd eps(nw);
  res.sampling_radius.assign(static_cast<std::size_t>(nB + 1), 0.0);
  for (int k = 0; k < nw; ++k) {
    xinit.row(k) = res.joints[static_cast<std::size_t>(k + 1)].transpose();
    eps(k) = std::min(s.c_distance * map.distance(res.joints[static_cast<std::size_t>(k + 1)]), s.max_sampling_radius);
    res.sampling_radius[static_cast<std::size_t>(k + 1)] = eps(k);
  }
  // Coarse-to-fine check order: most samples collide, and a collision is found sooner when the
  // first checks are spread over the whole trajectory.
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(npts));
  {
    std::vector<std::uint8_t> used(static_cast<std::size_t>(npts), 0);
    for (int stride = 32; stride >= 1; stride /= 2)
      for (int p = 0; p < npts; p += stride)
        if (!used[static_cast<std::size_t>(p)]) {
          used[static_cast<std::size_t>(p)] = 1;
          order.push_back(p);
        }
  }
  const long n_samples = std::max(1, sc.team_planner.samples);
  constexpr long kChunk = 256;
  const long n_chunks = (n_samples + kChunk - 1) / kChunk;
  // Phase 1 (parallel, chunked RNG streams -> identical for any thread count): draw the
  // waypoints of every sample and its cost (3.12) from the precomputed KKT solution map.
  const long stride_s = static_cast<long>(nw) * 3;
  std::vector<double> X(static_cast<std::size_t>(n_samples * stride_s));
  std::vector<double> cost(static_cast<std::size_t>(n_samples));
  const std::uint64_t seed = sc.team_planner.seed;
  parallel_for(static_cast<int>(n_chunks), sc.team_planner.threads, [&](int c) {
    {
      Random rng(seed, static_cast<std::uint64_t>(c));  // one stream per chunk
      for (long si = c * kChunk; si < std::min(n_samples, (c + 1) * kChunk); ++si) {
        Eigen::Map<Eigen::MatrixXd> xw(X.data() + si * stride_s, nw, 3);
        xw = xinit;
        if (si > 0)  // sample 0 is the interpolated A* path itself
          for (int k = 0; k < nw; ++k) {
            xw(k, 0) += rng.uniform(-eps(k), eps(k));
            xw(k, 1) += rng.uniform(-eps(k), eps(k));
            if (s.sample_z) xw(k, 2) += rng.uniform(-eps(k), eps(k));
          }
        double J = 0.0;
        for (int a = 0; a < 3; ++a) J += xw.col(a).dot(Q * xw.col(a)) + lin.col(a).dot(xw.col(a)) + kconst(a);
        cost[static_cast<std::size_t>(si)] = J;
      }
    }
  });
  // Phase 2: collision checks in increasing cost order (ties by index). The lowest-cost
  // collision-free sample is Algorithm 4's answer, so checking stops after the round of
  // kRound ranks that contains the first feasible one (all ranks when exact_feasible_count).
  std::vector<long> rank(static_cast<std::size_t>(n_samples));
  for (long i = 0; i < n_samples; ++i) rank[static_cast<std::size_t>(i)] = i;
  std::sort(rank.begin(), rank.end(), [&](long a, long b) {
    return cost[static_cast<std::size_t>(a)] < cost[static_cast<std::size_t>(b)] ||
           (cost[static_cast<std::size_t>(a)] == cost[static_cast<std::size_t>(b)] && a < b);
  });
  auto collision_free = [&](long si) -> std::uint8_t {
    const Eigen::Map<const Eigen::MatrixXd> xw(X.data() + si * stride_s, nw, 3);
    for (int oi = 0; oi < npts; ++oi) {
      const int p = order[static_cast<std::size_t>(oi)];
      const auto row = EG.row(p);
      const Vec3 pt(base(p, 0) + row.dot(xw.col(0)), base(p, 1) + row.dot(xw.col(1)), base(p, 2) + row.dot(xw.col(2)));
      if (map.occupied(pt)) return 0;
    }
    // Corridor compatibility: the cells of the two joints of every segment must span a free
    // box, so each segment gets a corridor seed containing both joints and consecutive corridors
    // overlap (docs/team_load.md, "Safe flight corridors").
    auto point = [&](int p) {
      if (p >= npts) return Vec3(sc.goal_load);
      const auto row = EG.row(p);
      return Vec3(base(p, 0) + row.dot(xw.col(0)), base(p, 1) + row.dot(xw.col(1)), base(p, 2) + row.dot(xw.col(2)));
    };
    Index3 prev = map.cell_of(point(0));
    for (int k = 0; k < nB; ++k) {
      const Index3 next = map.cell_of(point((k + 1) * nchk));
      if (!map.box_free(prev.cwiseMin(next), prev.cwiseMax(next))) return 1;
      prev = next;
    }
    return 2;
  };
  const long kRound = s.exact_feasible_count ? n_samples : 256;
  std::vector<std::uint8_t> feasible(static_cast<std::size_t>(n_samples), 0);
  // Preference: corridor-compatible (level 2) over merely collision-free (level 1). Once a
  // level-1 sample is known, at most kExtraRounds more rounds look for a level-2 one.
  constexpr long kExtraRounds = 8;
  long checked = 0, best_rank = -1, best1_rank = -1, n_feasible = 0, extra = 0;
  for (long r0 = 0; r0 < n_samples && best_rank < 0 && extra <= kExtraRounds; r0 += kRound) {
    const long r1 = std::min(n_samples, r0 + kRound);
    parallel_for(static_cast<int>((r1 - r0 + 15) / 16), sc.team_planner.threads, [&](int b) {  // blocks of 16 ranks
      for (long q = r0 + 16L * b; q < std::min(r1, r0 + 16L * (b + 1)); ++q)
        feasible[static_cast<std::size_t>(q)] = collision_free(rank[static_cast<std::size_t>(q)]);
    });
    checked = r1;
    if (best1_rank >= 0) ++extra;
    for (long q = r0; q < r1; ++q) {
      const std::uint8_t lv = feasible[static_cast<std::size_t>(q)];
      if (lv >= 1) ++n_feasible;
      if (lv == 2 && best_rank < 0) best_rank = q;
      if (lv >= 1 && best1_rank < 0) best1_rank = q;
    }
  }
  res.corridor_compatible = best_rank >= 0;
  if (best_rank < 0) best_rank = best1_rank;
  SampleBest win;
  win.feasible = n_feasible;
  if (best_rank >= 0) {
    win.index = rank[static_cast<std::size_t>(best_rank)];
    win.cost = cost[static_cast<std::size_t>(win.index)];
    win.xw = Eigen::Map<const Eigen::MatrixXd>(X.data() + win.index * stride_s, nw, 3);
  }
  res.checked_samples = static_cast<int>(checked);
  res.samples = static_cast<int>(n_samples);
  res.feasible_samples = static_cast<int>(win.feasible);
  res.timing.sampling_ms = ms_since(t);
  if (win.index < 0)
    return finish(Status::Infeasible, LoadStage::SamplingInfeasible,
                  fmt::format("none of the {} samples is collision-free", n_samples));
  Eigen::MatrixXd c_init(N, 3);
  for (int a = 0; a < 3; ++a) c_init.col(a) = kkt.G * win.xw.col(a) + kkt.F * bnd.col(a);
  res.initial = bernstein::PiecewiseBernstein(L, c_init);
  res.best_sample_cost = win.cost * hscale;

  const double jref = std::max(res.best_sample_cost, 1e-12);  // objective scale of Problem 2
  // Corridors and Problem 2: boxes first; when the QP is infeasible on them, polytopes
  // (docs/team_load.md, section 5).
  for (int attempt = 0; attempt < (s.polytope_corridors ? 2 : 1); ++attempt) {
  const bool polytopes = attempt == 1;
  res.polytope_corridors = polytopes;
  res.corridors.clear();
  // ---- Safe flight corridors around the best sample --------------------------------------
  t = Clock::now();
  const int max_cells = std::max(1, static_cast<int>(std::ceil(s.corridor_max_extent / map.resolution())));
  constexpr int kCorridorSamples = 20;
  res.corridors.reserve(static_cast<std::size_t>(nB));
  for (int k = 0; k < nB; ++k) {
    if (polytopes) {
      Corridor pc;
      if (polytope_corridor(map, res.initial.evaluate3(k * T), res.initial.evaluate3((k + 1) * T), s.polytope_extent, pc)) {
        res.corridors.push_back(std::move(pc));
        continue;
      }
    }
    std::vector<Index3> cells;
    for (int i = 0; i <= kCorridorSamples; ++i)
      cells.push_back(map.cell_of(res.initial.evaluate3((k + static_cast<double>(i) / kCorridorSamples) * T)));
    for (int i = 0; i <= nchk; ++i)  // the instants the sampling stage checked
      cells.push_back(map.cell_of(res.initial.evaluate3((k + static_cast<double>(i) / nchk) * T)));
    Index3 lo = cells.front(), hi = cells.front();
    for (const auto& c : cells) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    if (!map.box_free(lo, hi)) {
      lo = cells.front().cwiseMin(cells.back());
      hi = cells.front().cwiseMax(cells.back());
      if (!map.box_free(lo, hi)) {
        // Largest free prefix box along the curve starting at the segment start.
        lo = hi = cells.front();
        for (const auto& c : cells) {
          const Index3 nlo = lo.cwiseMin(c), nhi = hi.cwiseMax(c);
          if (!map.box_free(nlo, nhi)) break;
          lo = nlo;
          hi = nhi;
        }
        if (!map.box_free(lo, hi)) lo = hi = cells[kCorridorSamples / 2];
      }
    }
    res.corridors.push_back(grow_corridor(map, lo, hi, max_cells));
  }
  res.timing.corridor_ms += ms_since(t);

  // ---- Problem 2: the load QP ------------------------------------------------------------
  t = Clock::now();
  const TeamBounds& tb = res.bounds;
  // Objective through auxiliary variables: y = D_r c / s_y are the r-th derivative control points
  // (degree d - r) scaled by s_y = sqrt(J_ref), J_ref = best sample cost, so that
  //   int |x^(r)|^2 dt / J_ref = sum_k y_k' (T G_{d-r}) y_k      (G = Bernstein Gram matrix)
  // is O(1) with an O(1), well-conditioned Hessian. Writing the cost as c'Hc directly gives
  // H entries up to ~1e11 and an objective ~1e-9 after normalization, where the interior-point
  // gap tests (relative to max(1, |obj|)) stop far from the optimum.
  const int nd = d - s.cost_order + 1;           // control points of x^(r) per segment
  const int ny = 3 * nB * nd;
  const double sy = std::sqrt(jref);
  const Eigen::MatrixXd Gd = bernstein::segment_cost_hessian(d - s.cost_order, 0, 1.0);  // Gram
  const Eigen::MatrixXd Dr = bernstein::derivative_matrix(d, s.cost_order, T);
  const auto cc = bernstein::continuity_constraints(L, s.continuity_order);
  constexpr double kShrink = 1e-4;  // [m] keeps solver-tolerance excursions inside the cells
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(d + 1, d + 1);
  const Eigen::MatrixXd D2 = bernstein::derivative_matrix(d, 2, T);                 // (3.18)
  const Eigen::MatrixXd Cl = I + (tb.delta_max / tb.accel_max) * bernstein::elevation_matrix(d - 2, 2) * D2;  // (3.19)
  // The QP over the axes in `axes` (variables: their control points, then their derivative
  // variables, in that order). Only the corridors' half-spaces couple the axes: with box
  // corridors the problem is three independent QPs, solved side by side (a third of the size
  // each, and the factorization's cost grows faster than the size).
  auto axis_qp = [&](const std::vector<int>& axes) {
    const int na = static_cast<int>(axes.size());
    std::array<int, 3> pos{-1, -1, -1};  // axis -> its place in this problem
    for (int q = 0; q < na; ++q) pos[static_cast<std::size_t>(axes[static_cast<std::size_t>(q)])] = q;
    auto cp_col = [&](int a, int k, int j) { return pos[static_cast<std::size_t>(a)] * N + L.index(k, j); };
    const int y0 = na * N;
    auto y_col = [&](int a, int k, int m) { return y0 + (pos[static_cast<std::size_t>(a)] * nB + k) * nd + m; };
    const int nv = na * N + na * nB * nd;
    ConvexProblem qp(nv);
    for (int blk = 0; blk < na * nB; ++blk) qp.add_hessian(Eigen::MatrixXd(2.0 * T * Gd), y0 + blk * nd);
    {
      std::vector<Trip> ty;
      int row = 0;
      for (int a : axes)
        for (int k = 0; k < nB; ++k)
          for (int m = 0; m < nd; ++m, ++row) {
            const double rs = 1.0 / std::max(sy, Dr.row(m).cwiseAbs().maxCoeff());
            ty.emplace_back(row, y_col(a, k, m), rs * sy);
            for (int j = 0; j <= d; ++j)
              if (Dr(m, j) != 0.0) ty.emplace_back(row, cp_col(a, k, j), -rs * Dr(m, j));
          }
      SpMat Ay(row, nv);
      Ay.setFromTriplets(ty.begin(), ty.end());
      qp.add_equalities(Ay, Eigen::VectorXd::Zero(row));
    }
    for (int a : axes) {
      Eigen::VectorXd st = Eigen::VectorXd::Zero(s.boundary_order + 1), en = st;
      st(0) = sc.start_load(a);
      en(0) = sc.goal_load(a);
      auto eq = bernstein::stack(bernstein::boundary_constraints(L, st, en), cc);
      // row scaling for conditioning
      Eigen::VectorXd rs = Eigen::VectorXd::Zero(eq.A.rows());
      for (int kk = 0; kk < eq.A.outerSize(); ++kk)
        for (SpMat::InnerIterator it(eq.A, kk); it; ++it) rs(it.row()) = std::max(rs(it.row()), std::abs(it.value()));
      rs = rs.cwiseInverse();
      SpMat A = rs.asDiagonal() * eq.A;
      qp.add_equalities(A, rs.cwiseProduct(eq.b), cp_col(a, 0, 0));
    }
    IneqBuilder ib;
    for (int k = 0; k < nB; ++k) {
      const Corridor& cor = res.corridors[static_cast<std::size_t>(k)];
      // half-spaces n . c_j <= b on every control point, and on the clearance points (3.19)
      // (horizontal components offset, vertical as is); only in the problem of all three axes
      if (na == 3)
        for (std::size_t r = 0; r < cor.normals.size(); ++r) {
          const Vec3& nr = cor.normals[r];
          const Eigen::VectorXd hi = Eigen::VectorXd::Constant(d + 1, cor.offsets[r] - kShrink);
          const Eigen::VectorXd lo = Eigen::VectorXd::Constant(d + 1, -std::numeric_limits<double>::infinity());
          for (int pass = 0; pass < (s.clearance_constraints ? 2 : 1); ++pass) {
            Eigen::MatrixXd M(d + 1, 3 * (d + 1));
            for (int a = 0; a < 3; ++a) M.middleCols(a * (d + 1), d + 1) = nr(a) * (pass == 1 && a < 2 ? Cl : I);
            ib.add_split(M, d + 1, {cp_col(0, k, 0), cp_col(1, k, 0), cp_col(2, k, 0)}, lo, hi);
          }
        }
      for (int a : axes) {
        const int col0 = cp_col(a, k, 0);
        const Eigen::VectorXd lo = Eigen::VectorXd::Constant(d + 1, cor.lower(a) + kShrink);
        const Eigen::VectorXd hi = Eigen::VectorXd::Constant(d + 1, cor.upper(a) - kShrink);
        ib.add(I, col0, lo, hi);
        if (a < 2 && s.acceleration_constraints)
          ib.add(D2, col0, Eigen::VectorXd::Constant(d - 1, -tb.accel_max), Eigen::VectorXd::Constant(d - 1, tb.accel_max));
        if (a < 2 && s.clearance_constraints) ib.add(Cl, col0, lo, hi);
      }
    }
    SpMat Ain(ib.rows, nv);
    Ain.setFromTriplets(ib.t.begin(), ib.t.end());
    qp.add_inequalities(Ain, Eigen::Map<const Eigen::VectorXd>(ib.b.data(), static_cast<Eigen::Index>(ib.b.size())));
    return qp.solve(s.qp);
  };
  const bool coupled = !s.split_axes || std::any_of(res.corridors.begin(), res.corridors.end(),
                                                     [](const Corridor& c) { return !c.normals.empty(); });
  if (coupled) {
    res.qp = axis_qp({0, 1, 2});
  } else {
    std::array<ConvexResult, 3> part;
    parallel_for(3, sc.team_planner.threads, [&](int a) { part[static_cast<std::size_t>(a)] = axis_qp({a}); });
    ConvexResult& r = res.qp;
    r = ConvexResult{};
    r.status = Status::Solved;
    r.x = Eigen::VectorXd::Zero(3 * N + ny);
    for (int a = 0; a < 3; ++a) {
      const ConvexResult& p = part[static_cast<std::size_t>(a)];
      if (p.ok()) {
        r.x.segment(a * N, N) = p.x.head(N);
        r.x.segment(3 * N + a * nB * nd, nB * nd) = p.x.tail(nB * nd);
      } else if (r.ok()) {  // the first axis that failed decides
        r.status = p.status;
        r.message = fmt::format("{} (the {} axis)", p.message, "xyz"[a]);
        r.solver_code = p.solver_code;
      }
      r.objective += p.objective;
      r.iterations = std::max(r.iterations, p.iterations);
      r.solve_ms += p.solve_ms;
      r.primal_residual = std::max(r.primal_residual, p.primal_residual);
      r.dual_residual = std::max(r.dual_residual, p.dual_residual);
      r.almost = r.almost || p.almost;
    }
    if (r.ok()) r.message = part[0].message;
  }
  res.timing.qp_ms += ms_since(t);
  if (res.qp.ok()) break;
  }  // corridor attempts
  if (!res.qp.ok())
    return finish(res.qp.status == Status::Solved ? Status::Infeasible : res.qp.status, LoadStage::LoadQpInfeasible,
                  fmt::format("load QP (Problem 2): {}", res.qp.message));
  const Eigen::VectorXd& x = res.qp.x;
  res.trajectory = bernstein::PiecewiseBernstein::from_stacked(L, x.head(3 * N), 3);
  // int |x^(r)|^2 dt from the well-conditioned derivative variables (c'Hc loses digits).
  res.cost = res.qp.objective * jref;
  // Independent post-check on the grid (never report an unchecked "solved").
  for (int k = 0; k < nB; ++k) {
    const Eigen::MatrixXd cp = res.trajectory.segment_control_points(k);
    for (int j = 0; j <= d; ++j)
      if (!res.corridors[static_cast<std::size_t>(k)].contains(cp.row(j).transpose(), 1e-6))
        return finish(Status::Infeasible, LoadStage::LoadQpInfeasible,
                      fmt::format("load QP solution leaves corridor {} (control point {})", k, j));
  }
  res.timing.total_ms = ms_since(t_all);
  res.status = Status::Solved;
  res.failed_stage = LoadStage::None;
  res.message = fmt::format("load trajectory: best sample #{} ({} of {} checked samples feasible, {} drawn), QP {} iterations",
                            win.index, res.feasible_samples, res.checked_samples, res.samples, res.qp.iterations);
  return res;
}

}  // namespace slung::team
