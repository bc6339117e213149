// Occupancy grid + exact EDT for the team planner; see include/slung/team/map.hpp.
#include "slung/team/map.hpp"
#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"
#include "slung/core/parallel.hpp"
#include "slung/geometry/shapes.hpp"

namespace slung::team {
namespace {

constexpr std::size_t kMaxCells = 64u * 1024u * 1024u;
constexpr float kFar = 1e20f;

/// Axis-aligned half extents of an obstacle (cylinder z clipped later by the grid).
void obstacle_aabb(const Obstacle& ob, Vec3& lo, Vec3& hi) {
  switch (ob.shape) {
    case Obstacle::Shape::Box:
      lo = ob.min;
      hi = ob.max;
      return;
    case Obstacle::Shape::Cylinder:
      lo = Vec3(ob.center.x() - ob.radius, ob.center.y() - ob.radius, ob.z_min);
      hi = Vec3(ob.center.x() + ob.radius, ob.center.y() + ob.radius, ob.z_max);
      return;
    case Obstacle::Shape::Ellipsoid: {
      const double c = std::cos(ob.yaw), s = std::sin(ob.yaw);
      const Vec3& a = ob.semi_axes;
      const Vec3 e(std::hypot(a.x() * c, a.y() * s), std::hypot(a.x() * s, a.y() * c), a.z());
      lo = ob.center - e;
      hi = ob.center + e;
      return;
    }
  }
}

/// True when the signed distance of p to the obstacle is <= thr (exact, with cheap rejects).
bool within(const Obstacle& ob, const Vec3& p, double thr) {
  if (ob.shape == Obstacle::Shape::Ellipsoid) {
    const double c = std::cos(ob.yaw), s = std::sin(ob.yaw);
    const Vec3 d = p - ob.center;
    const Vec3 y(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
    // E + B(thr) lies inside the ellipsoid with semi-axes a + thr, and contains E.
    if ((y.array() / (ob.semi_axes.array() + thr)).square().sum() > 1.0) return false;
    if ((y.array() / ob.semi_axes.array()).square().sum() <= 1.0) return true;
  }
  return geometry::signed_distance(ob, p) <= thr;
}

// One 1-D squared-distance pass over `lines` independent lines of n cells (cell q of line L at
// index(L, q) in g), in chunks on both cores; pad adds one occupied cell beyond each end.
// binary: g holds only 0 (occupied) and free_value (the first pass), and each line is two sweeps
// for its nearest occupied cell instead of the lower envelope of parabolas: the same squared
// distances (integers, exact in float) wherever a line has an occupied cell, and free_value on
// a line without one (where the envelope gives free_value plus rounding; every user reads both
// as far: >= free_value / 2).
template <class Index>
void edt_pass(std::vector<float>& g, int lines, int n, int pad, int threads, bool binary, float free_value,
              Index&& index) {
  const int chunks = std::min(lines, 4 * resolve_threads(threads));
  parallel_for(chunks, threads, [&](int c) {
    std::vector<float> f(n + 2 * pad), d(n + 2 * pad), z(n + 2 * pad + 1);
    std::vector<int> v(n + 2 * pad);
    const int L0 = static_cast<int>(static_cast<long>(lines) * c / chunks);
    const int L1 = static_cast<int>(static_cast<long>(lines) * (c + 1) / chunks);
    for (int L = L0; L < L1; ++L) {
      if (binary) {
        constexpr int kNone = std::numeric_limits<int>::min() / 4;
        int last = pad ? -1 : kNone;  // nearest occupied cell at or before q
        for (int q = 0; q < n; ++q) {
          if (g[index(L, q)] == 0.0f) last = q;
          v[q] = last;
        }
        int next = pad ? n : -kNone;  // nearest occupied cell at or after q
        for (int q = n - 1; q >= 0; --q) {
          if (g[index(L, q)] == 0.0f) next = q;
          const long dq = std::min(static_cast<long>(q) - v[q], static_cast<long>(next) - q);
          g[index(L, q)] = dq >= static_cast<long>(n) + 2 ? free_value : static_cast<float>(dq * dq);
        }
        continue;
      }
      if (pad) f[0] = f[n + 1] = 0.0f;
      for (int q = 0; q < n; ++q) f[q + pad] = g[index(L, q)];
      distance_transform_1d(f.data(), n + 2 * pad, d.data(), v.data(), z.data());
      for (int q = 0; q < n; ++q) g[index(L, q)] = d[q + pad];
    }
  });
}

}  // namespace

OccupancyGrid::OccupancyGrid(const Vec3& lower, const Vec3& upper, double resolution, const std::string& bounds_keys)
    : lower_(lower), h_(resolution) {
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw InvalidInput(settings::key_of(&TeamPlannerSettings::grid_resolution), fmt::format("must be > 0, got {}", resolution));
  if (!lower.allFinite() || !upper.allFinite() || (upper.array() <= lower.array()).any())
    throw InvalidInput(bounds_keys, "the grid's bounds must be finite with upper > lower");
  const Vec3 n = ((upper - lower) / resolution).array().ceil();
  if (n.prod() > static_cast<double>(kMaxCells))
    throw InvalidInput(settings::key_of(&TeamPlannerSettings::grid_resolution),
                       fmt::format("the grid over {} at {} m has {:.3g} cells, more than the limit of {} (a coarser "
                                   "{} or a smaller extent of {})",
                                   bounds_keys, resolution, n.prod(), kMaxCells,
                                   settings::key_of(&TeamPlannerSettings::grid_resolution), bounds_keys));
  dims_ = n.cast<int>().cwiseMax(1);
  occ_.assign(static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z(), 0);
}

OccupancyGrid OccupancyGrid::from_scenario(const Scenario& sc, const MapSettings& s) {
  if (!(s.inflation >= 0.0)) throw InvalidInput("team_planner.inflation", "must be >= 0");
  Vec3 lo, hi;
  if (sc.world.has_bounds) {
    lo = sc.world.lower;
    hi = sc.world.upper;
  } else {
    const double pad = std::max(s.padding, 0.5 * (sc.goal_load - sc.start_load).head<2>().norm());
    lo = sc.start_load.cwiseMin(sc.goal_load) - Vec3(pad, pad, 0.0);
    hi = sc.start_load.cwiseMax(sc.goal_load) + Vec3(pad, pad, s.ceiling_padding);
    lo.z() = sc.world.lower.z();
    hi.z() = std::max(hi.z(), lo.z() + s.ceiling_padding);
  }
  OccupancyGrid g(lo, hi, s.resolution,
                  sc.world.has_bounds ? "world.bounds" : "start.load_position and goal.load_position");
  g.inflation_ = s.inflation;
  const double h = g.h_;
  const double thr = s.inflation + 0.5 * std::sqrt(3.0) * h;  // whole cell at >= inflation
  for (const Obstacle& ob : sc.obstacles) {
    throw_if_deadline_passed("map");
    Vec3 olo = Vec3::Zero(), ohi = Vec3::Zero();
    obstacle_aabb(ob, olo, ohi);
    olo.array() -= thr;
    ohi.array() += thr;
    Index3 c0, c1;
    for (int a = 0; a < 3; ++a) {
      const double l = std::clamp((olo(a) - lo(a)) / h - 0.5, -1.0, static_cast<double>(g.dims_(a)));
      const double u = std::clamp((ohi(a) - lo(a)) / h - 0.5, -1.0, static_cast<double>(g.dims_(a)));
      c0(a) = std::max(0, static_cast<int>(std::floor(l)));
      c1(a) = std::min(g.dims_(a) - 1, static_cast<int>(std::ceil(u)));
    }
    for (int k = c0.z(); k <= c1.z(); ++k)
      for (int j = c0.y(); j <= c1.y(); ++j)
        for (int i = c0.x(); i <= c1.x(); ++i) {
          const Index3 c(i, j, k);
          const std::size_t idx = g.linear(c);
          if (g.occ_[idx]) continue;
          if (within(ob, g.center_of(c), thr)) g.occ_[idx] = 1;
        }
  }
  if (sc.point_map) mark_map_points(g, *sc.point_map, thr);  // the map straight into the grid (map_points.cpp)
  if (s.floor_is_obstacle) {
    const double floor = sc.world.lower.z();
    for (int k = 0; k < g.dims_.z(); ++k) {
      if (g.center_of(Index3(0, 0, k)).z() - floor > thr) break;
      for (int j = 0; j < g.dims_.y(); ++j)
        for (int i = 0; i < g.dims_.x(); ++i) g.occ_[g.linear(Index3(i, j, k))] = 1;
    }
  }
  if (sc.world.has_bounds) {
    // The world's side walls are obstacles too (outside the grid, so the inflation above never
    // saw them): every cell within the inflation of a side wall is blocked, like the floor
    // (measured: load paths 0.4 m from a wall whose sectors then had no room above the load).
    for (int k = 0; k < g.dims_.z(); ++k)
      for (int j = 0; j < g.dims_.y(); ++j) {
        if (j % 64 == 0) throw_if_deadline_passed("map");
        for (int i = 0; i < g.dims_.x(); ++i) {
          const Vec3 c = g.center_of(Index3(i, j, k));
          const double wall = std::min({c.x() - sc.world.lower.x(), sc.world.upper.x() - c.x(), c.y() - sc.world.lower.y(),
                                        sc.world.upper.y() - c.y()});
          if (wall <= thr) g.occ_[g.linear(Index3(i, j, k))] = 1;
        }
      }
  }
  if (s.column_height > 0.0) {
    g.extrude_down(s.column_height);
    // The world's ceiling lies outside the grid, so extrude_down does not see it: block every
    // layer whose top is within column_height below it (the vehicles above the load need that
    // room; measured: free-space plans whose sectors hit the ceiling).
    if (sc.world.has_bounds)
      for (int k = 0; k < g.dims_.z(); ++k) {
        if (g.cell_max(Index3(0, 0, k)).z() < sc.world.upper.z() - s.column_height) continue;
        for (int j = 0; j < g.dims_.y(); ++j)
          for (int i = 0; i < g.dims_.x(); ++i) g.occ_[g.linear(Index3(i, j, k))] = 1;
      }
  }
  return g;
}

Index3 OccupancyGrid::unlinear(std::size_t idx) const {
  const auto nx = static_cast<std::size_t>(dims_.x()), ny = static_cast<std::size_t>(dims_.y());
  return Index3(static_cast<int>(idx % nx), static_cast<int>((idx / nx) % ny), static_cast<int>(idx / (nx * ny)));
}

Index3 OccupancyGrid::cell_of(const Vec3& p) const {
  const Vec3 f = ((p - lower_) / h_).array().floor();
  // Clamp to a safe int range before the cast (far-away points stay out of bounds).
  return f.cwiseMax(-1.0).cwiseMin(dims_.cast<double>().maxCoeff() + 1.0).cast<int>();
}

void OccupancyGrid::set_occupied(const Index3& c, bool value) {
  if (!in_bounds(c)) return;
  occ_[linear(c)] = value ? 1 : 0;
  dist_.clear();
  integral_.clear();
}

std::size_t OccupancyGrid::count_occupied() const {
  return static_cast<std::size_t>(std::count(occ_.begin(), occ_.end(), std::uint8_t{1}));
}

void OccupancyGrid::extrude_down(double height) {
  const int cells = static_cast<int>(std::ceil(height / h_ - 1e-9));
  if (cells <= 0) return;
  for (int j = 0; j < dims_.y(); ++j) {
    if (j % 64 == 0) throw_if_deadline_passed("map");
    for (int i = 0; i < dims_.x(); ++i) {
      int last_occ = std::numeric_limits<int>::max() / 2;  // nearest occupied k above (scan down)
      for (int k = dims_.z() - 1; k >= 0; --k) {
        const std::size_t idx = linear(Index3(i, j, k));
        if (occ_[idx]) {
          last_occ = k;
        } else if (last_occ - k <= cells) {
          occ_[idx] = 1;
        }
      }
    }
  }
  // Note: the loop marks cells from the original occupancy only because `last_occ` follows the
  // originally occupied cells; newly marked cells are not re-used as sources (they are set only
  // when an original cell lies within `cells` above).
  dist_.clear();
  integral_.clear();
}

void distance_transform_1d(const float* f, int n, float* d, int* v, float* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kFar;
  z[1] = kFar;
  for (int q = 1; q < n; ++q) {
    float s = ((f[q] + static_cast<float>(q) * q) - (f[v[k]] + static_cast<float>(v[k]) * v[k])) /
              (2.0f * static_cast<float>(q - v[k]));
    while (s <= z[k]) {
      --k;
      s = ((f[q] + static_cast<float>(q) * q) - (f[v[k]] + static_cast<float>(v[k]) * v[k])) /
          (2.0f * static_cast<float>(q - v[k]));
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kFar;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

void OccupancyGrid::inflate(double radius) {
  if (radius <= 0.0) return;
  compute_distance_field();
  for (std::size_t i = 0; i < occ_.size(); ++i)
    if (dist_[i] <= radius) occ_[i] = 1;
  dist_.clear();
  integral_.clear();
}

std::vector<float> OccupancyGrid::horizontal_sq_distance(bool border_occupied, int threads) const {
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  const float big = 1e12f;
  // Squared EDT over x and y only (per layer); with border_occupied, one occupied cell beyond
  // each side of the grid (the world's walls).
  const int pad = border_occupied ? 1 : 0;
  std::vector<float> g(occ_.size());
  for (std::size_t i = 0; i < occ_.size(); ++i) g[i] = occ_[i] ? 0.0f : big;
  throw_if_deadline_passed("map");
  edt_pass(g, ny * nz, nx, pad, threads, true, big, [&](int L, int q) { return linear(Index3(q, L % ny, L / ny)); });
  throw_if_deadline_passed("map");
  edt_pass(g, nx * nz, ny, pad, threads, false, big, [&](int L, int q) { return linear(Index3(L % nx, q, L / nx)); });
  return g;
}

void OccupancyGrid::inflate_horizontally(const std::vector<float>& horizontal_sq, double radius) {
  SLUNG_ASSERT(horizontal_sq.size() == occ_.size());
  if (radius <= 0.0) return;
  const float r2 = static_cast<float>((radius / h_) * (radius / h_));
  for (std::size_t i = 0; i < occ_.size(); ++i)
    if (horizontal_sq[i] <= r2) occ_[i] = 1;
  dist_.clear();
  integral_.clear();
}

void OccupancyGrid::inflate_horizontally(double radius, bool border_occupied, int threads) {
  if (radius <= 0.0) return;
  inflate_horizontally(horizontal_sq_distance(border_occupied, threads), radius);
}

void OccupancyGrid::compute_distance_field(int threads) {
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  // f = 0 at occupied cells; a large finite value elsewhere (keeps the parabola arithmetic
  // finite: q^2 + f must not overflow float for q < 2^12). Lines are independent: the passes
  // run on both cores with the same result.
  const float big = 1e12f;
  std::vector<float> g(occ_.size());
  for (std::size_t i = 0; i < occ_.size(); ++i) g[i] = occ_[i] ? 0.0f : big;
  throw_if_deadline_passed("map");
  edt_pass(g, ny * nz, nx, 0, threads, true, big, [&](int L, int q) { return linear(Index3(q, L % ny, L / ny)); });
  throw_if_deadline_passed("map");
  edt_pass(g, nx * nz, ny, 0, threads, false, big, [&](int L, int q) { return linear(Index3(L % nx, q, L / nx)); });
  throw_if_deadline_passed("map");
  edt_pass(g, nx * ny, nz, 0, threads, false, big, [&](int L, int q) { return linear(Index3(L % nx, L / nx, q)); });
  dist_.resize(occ_.size());
  for (std::size_t i = 0; i < occ_.size(); ++i)
    dist_[i] = g[i] >= 0.5f * big ? 1e9f : static_cast<float>(std::sqrt(g[i]) * h_);
}

double OccupancyGrid::distance(const Index3& c) const {
  SLUNG_ASSERT(has_distance_field());
  if (!in_bounds(c)) return 0.0;
  return dist_[linear(c)];
}

double OccupancyGrid::distance(const Vec3& p) const { return distance(cell_of(p)); }

void OccupancyGrid::compute_integral() {
  const int nx = dims_.x() + 1, ny = dims_.y() + 1, nz = dims_.z() + 1;
  integral_.assign(static_cast<std::size_t>(nx) * ny * nz, 0);
  auto I = [&](int i, int j, int k) -> std::int32_t& {
    return integral_[(static_cast<std::size_t>(k) * ny + j) * nx + i];
  };
  for (int k = 1; k < nz; ++k)
    for (int j = 1; j < ny; ++j)
      for (int i = 1; i < nx; ++i)
        I(i, j, k) = occ_[linear(Index3(i - 1, j - 1, k - 1))] + I(i - 1, j, k) + I(i, j - 1, k) + I(i, j, k - 1) -
                     I(i - 1, j - 1, k) - I(i - 1, j, k - 1) - I(i, j - 1, k - 1) + I(i - 1, j - 1, k - 1);
}

bool OccupancyGrid::box_free(const Index3& lo, const Index3& hi) const {
  if ((lo.array() > hi.array()).any()) return true;
  if (!in_bounds(lo) || !in_bounds(hi)) return false;
  if (!integral_.empty()) {
    const int nx = dims_.x() + 1, ny = dims_.y() + 1;
    auto I = [&](int i, int j, int k) { return integral_[(static_cast<std::size_t>(k) * ny + j) * nx + i]; };
    const int x0 = lo.x(), y0 = lo.y(), z0 = lo.z(), x1 = hi.x() + 1, y1 = hi.y() + 1, z1 = hi.z() + 1;
    const std::int64_t s = static_cast<std::int64_t>(I(x1, y1, z1)) - I(x0, y1, z1) - I(x1, y0, z1) - I(x1, y1, z0) +
                           I(x0, y0, z1) + I(x0, y1, z0) + I(x1, y0, z0) - I(x0, y0, z0);
    return s == 0;
  }
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i)
        if (occ_[linear(Index3(i, j, k))]) return false;
  return true;
}

}  // namespace slung::team
