// Seeded team scene generators, see include/slung/scenes/team_scenes.hpp and
// docs/team_benchmark.md (the families and why their parameters).
#include "slung/scenes/team_scenes.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slung/core/random.hpp"
#include "slung/io/scenario_io.hpp"

namespace slung::scenes {
namespace {

struct Cyl {
  double x, y, r;
};
struct Box {
  Vec3 lo, hi;
};

// The seed's team (Section 4.2.1): 0.762 kg vehicles, a 0.976 kg load, 1 m cables.
constexpr const char* kTeamHeader =
    "format: slung-scenario/1\n"
    "name: {}\n"
    "system: team\n"
    "vehicle: {{mass: 0.762, radius: 0.2, height: 0.15}}\n"
    "load: {{mass: 0.976, radius: 0.1}}\n"
    "cable: {{length: 1.0, radius: 0.02}}\n"
    "vehicles: {{count: {}, min_separation: 0.6}}\n"
    "start: {{load_position: [{:.4f}, {:.4f}, {:.4f}]}}\n"
    "goal: {{load_position: [{:.4f}, {:.4f}, {:.4f}]}}\n"
    "world: {{bounds: [[{:.4f}, {:.4f}, {:.4f}], [{:.4f}, {:.4f}, {:.4f}]]}}\n";

std::uint64_t family_stream(TeamFamily f) { return 0x5C3E0000ull + static_cast<std::uint64_t>(f); }

double cyl_gap(const Cyl& a, const Cyl& b) { return std::hypot(a.x - b.x, a.y - b.y) - a.r - b.r; }
double point_cyl(const Vec3& p, const Cyl& c) { return std::hypot(p.x() - c.x, p.y() - c.y) - c.r; }

struct TeamDraft {
  std::string name;
  int vehicles = 3;
  Vec3 start, goal, lo, hi;
  std::vector<Cyl> cyl;
  std::vector<Box> box;
  double min_gap = 0.0;
};

GeneratedScene finish(const TeamDraft& d) {
  std::string y = fmt::format(kTeamHeader, d.name, d.vehicles, d.start.x(), d.start.y(), d.start.z(), d.goal.x(),
                              d.goal.y(), d.goal.z(), d.lo.x(), d.lo.y(), d.lo.z(), d.hi.x(), d.hi.y(), d.hi.z());
  if (d.cyl.empty() && d.box.empty()) {
    y += "obstacles: []\n";
  } else {
    y += "obstacles:\n";
    for (std::size_t i = 0; i < d.cyl.size(); ++i)
      y += fmt::format("  - {{shape: cylinder, name: c{}, center: [{:.4f}, {:.4f}], radius: {:.4f}}}\n", i, d.cyl[i].x,
                       d.cyl[i].y, d.cyl[i].r);
    for (std::size_t i = 0; i < d.box.size(); ++i)
      y += fmt::format("  - {{shape: box, name: b{}, min: [{:.4f}, {:.4f}, {:.4f}], max: [{:.4f}, {:.4f}, {:.4f}]}}\n",
                       i, d.box[i].lo.x(), d.box[i].lo.y(), d.box[i].lo.z(), d.box[i].hi.x(), d.box[i].hi.y(),
                       d.box[i].hi.z());
  }
  GeneratedScene g;
  g.yaml = y;
  g.scenario = io::parse_scenario(y, d.name + ".yaml");
  g.vehicles = d.vehicles;
  g.min_gap = d.min_gap;
  return g;
}

// Families (a)-(c): cylinders between start (0, 0, 1) and goal (12, 0, 1), world 15 x 9 x 3.5 m.
TeamDraft cylinders(Random& rng, double gap, int vehicles) {
  TeamDraft d;
  d.vehicles = vehicles;
  d.start = Vec3(0, 0, 1);
  d.goal = Vec3(12, 0, 1);
  d.lo = Vec3(-1.5, -4.5, 0);
  d.hi = Vec3(13.5, 4.5, 3.5);
  const int count = static_cast<int>(rng.integer(2, 6));
  d.min_gap = gap;
  for (int tries = 0; static_cast<int>(d.cyl.size()) < count && tries < 10000; ++tries) {
    const Cyl c{rng.uniform(1.0, 11.0), rng.uniform(-2.5, 2.5), rng.uniform(0.3, 0.5)};
    if (point_cyl(d.start, c) < 1.5 || point_cyl(d.goal, c) < 1.5) continue;
    bool ok = true;
    for (const auto& o : d.cyl) ok = ok && cyl_gap(c, o) >= gap;
    if (ok) d.cyl.push_back(c);
  }
  return d;
}

// (d): a wall across the whole world (two boxes, floor to ceiling) with a passage; the straight
// path crosses the wall at up to 30 deg, aimed near (not at) the passage.
TeamDraft passage(Random& rng, int vehicles) {
  TeamDraft d;
  d.vehicles = vehicles;
  const double xw = rng.uniform(5.0, 7.0), t = rng.uniform(0.3, 1.0), w = rng.uniform(1.5, 2.5);
  const double yc = rng.uniform(-2.0, 2.0);
  d.min_gap = w;
  d.lo = Vec3(xw - 7.0, -4.5, 0);
  d.hi = Vec3(xw + t + 7.0, 4.5, 3.5);
  for (;;) {
    const double th = rng.uniform(-M_PI / 6, M_PI / 6), yx = yc + rng.uniform(-1.0, 1.0);
    const Vec3 p(xw + 0.5 * t, yx, 0.0), u(std::cos(th), std::sin(th), 0.0);
    d.start = p - 5.5 * u + Vec3(0, 0, rng.uniform(0.8, 1.5));
    d.goal = p + 5.5 * u + Vec3(0, 0, rng.uniform(0.8, 1.5));
    if (std::abs(d.start.y()) <= 3.5 && std::abs(d.goal.y()) <= 3.5) break;
  }
  d.box.push_back({Vec3(xw, d.lo.y(), d.lo.z()), Vec3(xw + t, yc - 0.5 * w, d.hi.z())});
  d.box.push_back({Vec3(xw, yc + 0.5 * w, d.lo.z()), Vec3(xw + t, d.hi.y(), d.hi.z())});
  return d;
}

// (e): free space, 2-30 m in any horizontal direction, heights 0.8-2 m; bounds 3 m around.
TeamDraft free_space(Random& rng, int vehicles) {
  TeamDraft d;
  d.vehicles = vehicles;
  const double D = rng.uniform(2.0, 30.0), az = rng.uniform(-M_PI, M_PI);
  d.start = Vec3(0, 0, rng.uniform(0.8, 2.0));
  const double z1 = rng.uniform(0.8, 2.0);
  const double h = std::sqrt(std::max(0.0, D * D - (z1 - d.start.z()) * (z1 - d.start.z())));
  d.goal = Vec3(h * std::cos(az), h * std::sin(az), z1);
  d.lo = d.start.cwiseMin(d.goal) - Vec3(3, 3, 0);
  d.hi = d.start.cwiseMax(d.goal) + Vec3(3, 3, 0);
  d.lo.z() = 0.0;
  d.hi.z() = 3.5;
  d.min_gap = 1e9;
  return d;
}

// (f) window: two boxes across the world's width and height, a 1.0-1.5 m window between them;
// start and goal 2-3 m either side. World 6 m wide, 3 m high.
TeamDraft window(Random& rng, int vehicles) {
  TeamDraft d;
  d.vehicles = vehicles;
  const double t = rng.uniform(0.2, 0.5), w = rng.uniform(1.0, 1.5), yc = rng.uniform(-0.5, 0.5);
  const double ds = rng.uniform(2.0, 3.0), dg = rng.uniform(2.0, 3.0);
  d.min_gap = w;
  d.start = Vec3(-ds, rng.uniform(-0.8, 0.8), 1.0);
  d.goal = Vec3(t + dg, rng.uniform(-0.8, 0.8), 1.0);
  d.lo = Vec3(-ds - 1.5, -3.0, 0.0);
  d.hi = Vec3(t + dg + 1.5, 3.0, 3.0);
  d.box.push_back({Vec3(0, d.lo.y(), d.lo.z()), Vec3(t, yc - 0.5 * w, d.hi.z())});
  d.box.push_back({Vec3(0, yc + 0.5 * w, d.lo.z()), Vec3(t, d.hi.y(), d.hi.z())});
  return d;
}

// (f) forest: pillars r 0.1-0.25 m in a 3-5 m deep band across the 6 m wide world, every gap
// (pillar-pillar and pillar-wall) >= 0.9 m; start and goal 2-3 m either side of the band.
TeamDraft forest(Random& rng, int vehicles) {
  TeamDraft d;
  d.vehicles = vehicles;
  const double depth = rng.uniform(3.0, 5.0), ds = rng.uniform(2.0, 3.0), dg = rng.uniform(2.0, 3.0);
  const double gap = 0.9;
  d.min_gap = gap;
  d.start = Vec3(-ds, rng.uniform(-0.8, 0.8), 1.0);
  d.goal = Vec3(depth + dg, rng.uniform(-0.8, 0.8), 1.0);
  d.lo = Vec3(-ds - 1.5, -3.0, 0.0);
  d.hi = Vec3(depth + dg + 1.5, 3.0, 3.0);
  const int target = static_cast<int>(std::round(depth * 6.0 * 0.35));  // ~0.35 pillars per m^2
  for (int tries = 0; static_cast<int>(d.cyl.size()) < target && tries < 20000; ++tries) {
    const Cyl c{rng.uniform(0.0, depth), rng.uniform(d.lo.y(), d.hi.y()), rng.uniform(0.1, 0.25)};
    if (c.y - c.r - d.lo.y() < gap && c.y - c.r - d.lo.y() > 0) continue;   // no pocket at a wall
    if (d.hi.y() - c.y - c.r < gap && d.hi.y() - c.y - c.r > 0) continue;
    if (c.y - c.r < d.lo.y() || c.y + c.r > d.hi.y()) continue;
    bool ok = true;
    for (const auto& o : d.cyl) ok = ok && cyl_gap(c, o) >= gap;
    if (ok) d.cyl.push_back(c);
  }
  return d;
}

}  // namespace

const char* to_string(TeamFamily f) {
  switch (f) {
    case TeamFamily::Cylinders: return "cylinders";
    case TeamFamily::CylindersTight: return "cylinders_tight";
    case TeamFamily::Six: return "six";
    case TeamFamily::Passage: return "passage";
    case TeamFamily::Free: return "free";
    case TeamFamily::Window: return "window";
    case TeamFamily::Forest: return "forest";
  }
  return "unknown";
}

std::optional<TeamFamily> team_family_from_string(std::string_view name) {
  for (TeamFamily f : kAllTeamFamilies)
    if (name == to_string(f)) return f;
  return std::nullopt;
}

GeneratedScene generate_team_scene(TeamFamily family, std::uint64_t seed, int vehicles) {
  Random rng(seed, family_stream(family));
  auto count = [&](int lo, int hi) { return vehicles > 0 ? vehicles : static_cast<int>(rng.integer(lo, hi)); };
  TeamDraft d;
  switch (family) {
    case TeamFamily::Cylinders: d = cylinders(rng, 2.0, count(3, 5)); break;
    case TeamFamily::CylindersTight: d = cylinders(rng, 1.6, count(3, 3)); break;
    case TeamFamily::Six: d = cylinders(rng, 2.5, count(6, 6)); break;
    case TeamFamily::Passage: d = passage(rng, count(3, 5)); break;
    case TeamFamily::Free: d = free_space(rng, count(2, 6)); break;
    case TeamFamily::Window: d = window(rng, count(2, 6)); break;
    case TeamFamily::Forest: d = forest(rng, count(2, 6)); break;
  }
  d.name = fmt::format("{}_{}", to_string(family), seed);
  return finish(d);
}

}  // namespace slung::scenes
