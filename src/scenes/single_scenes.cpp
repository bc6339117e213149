// Seeded single-vehicle scene generators, see include/slung/scenes/single_scenes.hpp and
// docs/planner.md ("Plan to the goal": the families and why their parameters).
#include "slung/scenes/single_scenes.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"

namespace slung::scenes {
namespace {

using Vec2 = Eigen::Vector2d;

// The seed's vehicle, load and cable (Table 4.1, examples/gap.yaml).
constexpr const char* kSingleHeader =
    "format: slung-scenario/1\n"
    "name: {}\n"
    "system: single\n"
    "vehicle: {{mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {{a: -7.904, b: 7.979}}}}\n"
    "load: {{mass: 0.152, radius: 0.05}}\n"
    "cable: {{length: 1.2, radius: 0.1}}\n"
    "start: {{load_position: [{:.4f}, {:.4f}, {:.4f}]}}\n"
    "goal: {{load_position: [{:.4f}, {:.4f}, {:.4f}]}}\n";

std::uint64_t family_stream(SingleFamily f) { return 0x51E60000ull + static_cast<std::uint64_t>(f); }

// A vertical obstacle: an ellipsoid (semi-axes r, r2, 3 m about z = 1.5 m) or a cylinder
// (radius r, z in [0, 4] m), axis at (x, y).
struct Column {
  double x, y, r, r2, yaw;
  bool cylinder;
  double reach() const { return std::max(r, r2); }
};

struct Draft {
  std::string name;
  Vec3 start, goal;
  std::vector<Column> columns;
  std::vector<std::string> extra;  // further obstacle lines
};

double horizontal(const Vec3& p, const Column& c) { return std::hypot(p.x() - c.x, p.y() - c.y); }

// Start and goal at a random azimuth, `d` apart, heights in [z_lo, z_hi] (the climb at most
// what the distance allows).
void place_ends(Random& rng, Draft& d, double dist, double z_lo, double z_hi) {
  const double az = rng.uniform(-M_PI, M_PI);
  const double z0 = rng.uniform(z_lo, z_hi);
  const double dz_max = std::min(z_hi - z0, 0.8 * dist), dz_min = std::max(z_lo - z0, -0.8 * dist);
  const double dz = rng.uniform(dz_min, dz_max);
  const double h = std::sqrt(std::max(0.0, dist * dist - dz * dz));
  d.start = Vec3(0.0, 0.0, z0);
  d.goal = Vec3(h * std::cos(az), h * std::sin(az), z0 + dz);
}

// Columns along the path: centre at fraction [f_lo, f_hi] of the way, up to `lateral` m off
// the line, surfaces >= 1.8 m apart, axes >= r + 1.2 m from start and goal (the vehicle, 0.35 m,
// and the planner's enclosing ellipsoids stay clear there).
void place_columns(Random& rng, Draft& d, int count, double f_lo, double f_hi, double lateral) {
  const Vec3 dir = d.goal - d.start;
  const Vec2 along(dir.x(), dir.y());
  const double len = along.norm();
  const Vec2 u = len > 1e-9 ? Vec2(along / len) : Vec2(1, 0);
  const Vec2 n(-u.y(), u.x());
  for (int tries = 0; static_cast<int>(d.columns.size()) < count && tries < 10000; ++tries) {
    const double f = rng.uniform(f_lo, f_hi), off = rng.uniform(-lateral, lateral);
    const Vec2 p = Vec2(d.start.x(), d.start.y()) + f * along + off * n;
    Column c{p.x(), p.y(), rng.uniform(0.3, 0.6), 0.0, rng.uniform(0.0, 180.0), rng.uniform() < 0.5};
    c.r2 = c.cylinder ? c.r : rng.uniform(0.3, 0.6);
    if (horizontal(d.start, c) < c.reach() + 1.2 || horizontal(d.goal, c) < c.reach() + 1.2) continue;
    bool ok = true;
    for (const auto& o : d.columns) ok = ok && std::hypot(c.x - o.x, c.y - o.y) - c.reach() - o.reach() >= 1.8;
    if (ok) d.columns.push_back(c);
  }
}

// Two bars across the path at its middle, yawed up to 20 deg from square, leaving a horizontal
// gap of `gap` m whose centre is near the start height + 0.3 m.
void place_gap(Random& rng, Draft& d) {
  const Vec3 mid = 0.5 * (d.start + d.goal);
  const Vec3 dir = d.goal - d.start;
  const double yaw = std::atan2(dir.y(), dir.x()) * 180.0 / M_PI + rng.uniform(-20.0, 20.0);
  const double gap = rng.uniform(1.25, 1.6), zc = 0.5 * (d.start.z() + d.goal.z()) + rng.uniform(0.1, 0.4);
  const double thick = rng.uniform(0.15, 0.3), span = rng.uniform(2.5, 3.5);
  const double lower_top = zc - 0.5 * gap, upper_bottom = zc + 0.5 * gap;
  const double lower_sz = 0.5 * lower_top + 0.05, upper_sz = rng.uniform(0.3, 0.5);
  d.extra.push_back(fmt::format(
      "  - {{name: upper, shape: ellipsoid, center: [{:.4f}, {:.4f}, {:.4f}], semi_axes: [{:.4f}, {:.4f}, {:.4f}], "
      "yaw_deg: {:.3f}}}\n",
      mid.x(), mid.y(), upper_bottom + upper_sz, thick, span, upper_sz, yaw));
  d.extra.push_back(fmt::format(
      "  - {{name: lower, shape: ellipsoid, center: [{:.4f}, {:.4f}, {:.4f}], semi_axes: [{:.4f}, {:.4f}, {:.4f}], "
      "yaw_deg: {:.3f}}}\n",
      mid.x(), mid.y(), lower_top - lower_sz, thick, span, lower_sz, yaw));
}

GeneratedSingleScene finish(const Draft& d) {
  std::string y = fmt::format(kSingleHeader, d.name, d.start.x(), d.start.y(), d.start.z(), d.goal.x(), d.goal.y(),
                              d.goal.z());
  if (d.columns.empty() && d.extra.empty()) {
    y += "obstacles: []\n";
  } else {
    y += "obstacles:\n";
    for (std::size_t i = 0; i < d.columns.size(); ++i) {
      const Column& c = d.columns[i];
      if (c.cylinder)
        y += fmt::format("  - {{name: c{}, shape: cylinder, center: [{:.4f}, {:.4f}], radius: {:.4f}, z_range: [0, 4]}}\n",
                         i, c.x, c.y, c.r);
      else
        y += fmt::format(
            "  - {{name: e{}, shape: ellipsoid, center: [{:.4f}, {:.4f}, 1.5], semi_axes: [{:.4f}, {:.4f}, 3.0], "
            "yaw_deg: {:.3f}}}\n",
            i, c.x, c.y, c.r, c.r2, c.yaw);
    }
    for (const auto& e : d.extra) y += e;
  }
  GeneratedSingleScene g;
  g.yaml = y;
  g.scenario = io::parse_scenario(y, d.name + ".yaml");
  g.distance = (d.goal - d.start).norm();
  return g;
}

}  // namespace

const char* to_string(SingleFamily f) {
  switch (f) {
    case SingleFamily::Free: return "free";
    case SingleFamily::Obstacles: return "obstacles";
    case SingleFamily::Gap: return "gap";
    case SingleFamily::Long: return "long";
  }
  return "unknown";
}

std::optional<SingleFamily> single_family_from_string(std::string_view name) {
  for (SingleFamily f : kAllSingleFamilies)
    if (name == to_string(f)) return f;
  return std::nullopt;
}

GeneratedSingleScene generate_single_scene(SingleFamily family, std::uint64_t seed) {
  Random rng(seed, family_stream(family));
  Draft d;
  switch (family) {
    case SingleFamily::Free:
      place_ends(rng, d, 0.5 * std::pow(100.0, rng.uniform()), 0.8, 3.0);
      break;
    case SingleFamily::Obstacles:
      place_ends(rng, d, rng.uniform(6.0, 8.0), 1.0, 1.8);
      place_columns(rng, d, static_cast<int>(rng.integer(1, 3)), 0.25, 0.75, 0.8);
      break;
    case SingleFamily::Gap:
      place_ends(rng, d, rng.uniform(6.0, 8.0), 1.2, 1.5);
      place_gap(rng, d);
      break;
    case SingleFamily::Long:
      place_ends(rng, d, rng.uniform(10.0, 50.0), 1.0, 2.0);
      place_columns(rng, d, static_cast<int>(rng.integer(2, 8)), 0.1, 0.9, 1.0);
      break;
  }
  d.name = fmt::format("single_{}_{}", to_string(family), seed);
  return finish(d);
}

}  // namespace slung::scenes
