// 26-connected A* on the occupancy grid; see include/slung/team/astar.hpp.
#include "slung/team/astar.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"

namespace slung::team {

const char* to_string(AStarStatus s) {
  switch (s) {
    case AStarStatus::Found: return "found";
    case AStarStatus::NoPath: return "no_path";
    case AStarStatus::StartBlocked: return "start_blocked";
    case AStarStatus::GoalBlocked: return "goal_blocked";
    case AStarStatus::ExpansionLimit: return "expansion_limit";
  }
  return "unknown";
}

bool reachable(const OccupancyGrid& grid, const Index3& from, const Index3& to) {
  if (grid.occupied(from) || grid.occupied(to)) return false;
  const Index3 dims = grid.dims();
  const std::size_t N = grid.size();
  std::vector<std::uint8_t> seen(N, 0);
  std::vector<std::uint32_t> queue;
  queue.reserve(4096);
  const std::size_t target = grid.linear(to);
  const std::size_t first = grid.linear(from);
  seen[first] = 1;
  queue.push_back(static_cast<std::uint32_t>(first));
  const std::size_t nx = static_cast<std::size_t>(dims.x()), nxy = nx * static_cast<std::size_t>(dims.y());
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::size_t u = queue[head];
    if (u == target) return true;
    if ((head & 65535) == 65535) throw_if_deadline_passed("astar");
    const int i = static_cast<int>(u % nx), j = static_cast<int>((u / nx) % dims.y()), k = static_cast<int>(u / nxy);
    auto visit = [&](bool inside, std::size_t v) {
      if (!inside || seen[v] || grid.occupied_linear(v)) return;
      seen[v] = 1;
      queue.push_back(static_cast<std::uint32_t>(v));
    };
    visit(i > 0, u - 1);
    visit(i + 1 < dims.x(), u + 1);
    visit(j > 0, u - nx);
    visit(j + 1 < dims.y(), u + nx);
    visit(k > 0, u - nxy);
    visit(k + 1 < dims.z(), u + nxy);
  }
  return false;
}

AStarResult astar(const OccupancyGrid& grid, const Vec3& start, const Vec3& goal, const AStarSettings& settings) {
  if (!start.allFinite() || !goal.allFinite()) throw InvalidInput("astar.start", "start/goal must be finite");
  AStarResult res;
  const Index3 s = grid.cell_of(start), g = grid.cell_of(goal);
  if (grid.occupied(s)) {
    res.status = AStarStatus::StartBlocked;
    return res;
  }
  if (grid.occupied(g)) {
    res.status = AStarStatus::GoalBlocked;
    return res;
  }
  // The 26 moves; each with the bits (of the 3x3x3 neighbourhood, bit (dz+1)*9 + (dy+1)*3 + dx+1)
  // of the cells that must be free: the target, and without corner cutting every cell of the
  // move's bounding cube (the axis neighbours of a face diagonal; also the face diagonals of a
  // cube diagonal).
  struct Move {
    Index3 d;
    float cost;
    std::uint32_t need;
    std::int64_t offset;  // linear index difference
  };
  auto bit = [](int dx, int dy, int dz) { return std::uint32_t{1} << ((dz + 1) * 9 + (dy + 1) * 3 + dx + 1); };
  const Index3 dims = grid.dims();
  const std::int64_t sx = 1, sy = dims.x(), sz = static_cast<std::int64_t>(dims.x()) * dims.y();
  std::vector<Move> moves;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!(dx || dy || dz)) continue;
        Move m{Index3(dx, dy, dz), static_cast<float>(std::sqrt(dx * dx + dy * dy + dz * dz)), 0, dx * sx + dy * sy + dz * sz};
        if (settings.allow_corner_cutting) {
          m.need = bit(dx, dy, dz);
        } else {  // every cell (ex, ey, ez) with e in {0, d} per axis, but the start itself
          for (int ez = std::min(0, dz); ez <= std::max(0, dz); ++ez)
            for (int ey = std::min(0, dy); ey <= std::max(0, dy); ++ey)
              for (int ex = std::min(0, dx); ex <= std::max(0, dx); ++ex)
                if (ex || ey || ez) m.need |= bit(ex, ey, ez);
        }
        moves.push_back(m);
      }

  // Without corner cutting, a 26-connected move needs its axis neighbours free, so the goal is
  // reachable exactly when it is 6-connected to the start: a flood fill (no heap, a byte per
  // cell) answers "no path" far faster than an exhaustive A* (measured, thread CPU time on
  // team_cluttered's roomiest level: 0.3 ms instead of 14 ms; 0.6 ms extra where a path exists).
  if (settings.reachability_check && !settings.allow_corner_cutting && !reachable(grid, s, g)) {
    res.status = AStarStatus::NoPath;
    return res;
  }
  const bool use_clearance = settings.clearance_weight > 0.0;
  if (use_clearance && !grid.has_distance_field())
    throw InvalidInput("astar.clearance_weight", "needs the grid's distance field (compute_distance_field)");
  if (use_clearance && !(settings.clearance_distance > 0.0))
    throw InvalidInput("astar.clearance_distance", "must be > 0");
  const std::size_t N = grid.size();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> gcost(N, kInf);
  std::vector<std::int32_t> parent(N, -1);
  std::vector<std::uint8_t> closed(N, 0);
  const float hw = static_cast<float>(std::max(1.0, settings.heuristic_weight));
  // Euclidean distance: admissible and consistent. (The 26-connected grid distance is tighter
  // and expands 3x fewer cells, but every optimal grid path then ties in f and the one returned
  // takes its diagonal steps first: team_four's load path got a kink at the start and a load
  // cost 20x higher. The Euclidean f prefers cells near the straight line.)
  auto heuristic = [&](const Index3& c) { return hw * static_cast<float>((c - g).cast<double>().norm()); };
  // Ties in f go to the node nearer the goal (smaller h, i.e. deeper): the same optimal cost,
  // far fewer expansions in open space, where many cells share the straight line's f.
  struct Node {
    float f, h;
    std::uint32_t index;
    bool operator>(const Node& o) const { return f > o.f || (f == o.f && h > o.h); }
  };
  std::priority_queue<Node, std::vector<Node>, std::greater<>> open;
  const std::size_t si = grid.linear(s), gi = grid.linear(g);
  gcost[si] = 0.0f;
  open.push({heuristic(s), heuristic(s), static_cast<std::uint32_t>(si)});
  bool found = false;
  while (!open.empty()) {
    const std::uint32_t ui = open.top().index;
    open.pop();
    if (closed[ui]) continue;
    closed[ui] = 1;
    if ((++res.expansions & 4095) == 0) throw_if_deadline_passed("astar");  // --time-limit
    if (ui == gi) {
      found = true;
      break;
    }
    if (settings.max_expansions && res.expansions >= settings.max_expansions) {
      res.status = AStarStatus::ExpansionLimit;
      return res;
    }
    const Index3 u = grid.unlinear(ui);
    // occupancy of the 3x3x3 neighbourhood (outside the grid counts as occupied)
    std::uint32_t blocked = 0;
    const bool interior = (u.array() > 0).all() && (u.array() < dims.array() - 1).all();
    for (int dz = -1, b = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx, ++b) {
          const bool occ = interior ? grid.occupied_linear(static_cast<std::size_t>(static_cast<std::int64_t>(ui) + dx * sx + dy * sy + dz * sz))
                                    : grid.occupied(Index3(u.x() + dx, u.y() + dy, u.z() + dz));
          blocked |= static_cast<std::uint32_t>(occ) << b;
        }
    for (const Move& m : moves) {
      if (blocked & m.need) continue;
      const Index3 v = u + m.d;
      const std::size_t vi = static_cast<std::size_t>(static_cast<std::int64_t>(ui) + m.offset);
      if (closed[vi]) continue;
      float step = m.cost;
      if (use_clearance) {
        const double dist = grid.distance(v);
        step *= static_cast<float>(1.0 + settings.clearance_weight * std::max(0.0, 1.0 - dist / settings.clearance_distance));
      }
      const float ng = gcost[ui] + step;
      if (ng < gcost[vi]) {
        gcost[vi] = ng;
        parent[vi] = static_cast<std::int32_t>(ui);
        const float h = heuristic(v);
        open.push({ng + h, h, static_cast<std::uint32_t>(vi)});
      }
    }
  }
  if (!found) {
    res.status = AStarStatus::NoPath;
    return res;
  }
  for (std::int64_t c = static_cast<std::int64_t>(gi); c >= 0; c = parent[static_cast<std::size_t>(c)])
    res.cells.push_back(grid.unlinear(static_cast<std::size_t>(c)));
  std::reverse(res.cells.begin(), res.cells.end());
  res.path.push_back(start);
  for (std::size_t i = 1; i + 1 < res.cells.size(); ++i) res.path.push_back(grid.center_of(res.cells[i]));
  res.path.push_back(goal);
  for (std::size_t i = 1; i < res.path.size(); ++i) res.length += (res.path[i] - res.path[i - 1]).norm();
  res.status = AStarStatus::Found;
  return res;
}

std::vector<Vec3> resample_polyline(const std::vector<Vec3>& path, int n_points) {
  if (path.empty()) throw InvalidInput("resample.path", "empty polyline");
  if (n_points < 2) throw InvalidInput("resample.n_points", fmt::format("must be >= 2, got {}", n_points));
  std::vector<double> s(path.size(), 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) s[i] = s[i - 1] + (path[i] - path[i - 1]).norm();
  const double L = s.back();
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(n_points));
  std::size_t seg = 0;
  for (int k = 0; k < n_points; ++k) {
    const double target = L * k / (n_points - 1);
    while (seg + 2 < path.size() && s[seg + 1] < target) ++seg;
    if (path.size() == 1 || L <= 0.0) {
      out.push_back(path.front());
      continue;
    }
    const double len = s[seg + 1] - s[seg];
    const double a = len > 0.0 ? std::clamp((target - s[seg]) / len, 0.0, 1.0) : 0.0;
    out.push_back(path[seg] + a * (path[seg + 1] - path[seg]));
  }
  out.front() = path.front();
  out.back() = path.back();
  return out;
}

}  // namespace slung::team
