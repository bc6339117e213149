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
  struct Move {
    Index3 d;
    float cost;
  };
  std::vector<Move> moves;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz)
          moves.push_back({Index3(dx, dy, dz), static_cast<float>(std::sqrt(dx * dx + dy * dy + dz * dz))});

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
  auto heuristic = [&](const Index3& c) { return hw * static_cast<float>((c - g).cast<double>().norm()); };
  using Node = std::pair<float, std::uint32_t>;  // f, linear index
  std::priority_queue<Node, std::vector<Node>, std::greater<>> open;
  const std::size_t si = grid.linear(s), gi = grid.linear(g);
  gcost[si] = 0.0f;
  open.push({heuristic(s), static_cast<std::uint32_t>(si)});
  bool found = false;
  while (!open.empty()) {
    const auto [f, ui] = open.top();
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
    for (const Move& m : moves) {
      const Index3 v = u + m.d;
      if (grid.occupied(v)) continue;
      if (!settings.allow_corner_cutting && m.cost > 1.5f) {
        // Diagonal: every cell of the move's bounding cube must be free (no corner cutting).
        bool ok = true;
        for (int a = 0; a < 3 && ok; ++a)
          if (m.d(a) != 0) {
            Index3 w = u;
            w(a) += m.d(a);
            if (grid.occupied(w)) ok = false;
          }
        if (ok && m.cost > 1.6f)  // 3D diagonal: the three face-diagonal cells too
          for (int a = 0; a < 3 && ok; ++a) {
            Index3 w = v;
            w(a) -= m.d(a);
            if (grid.occupied(w)) ok = false;
          }
        if (!ok) continue;
      }
      const std::size_t vi = grid.linear(v);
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
        open.push({ng + heuristic(v), static_cast<std::uint32_t>(vi)});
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
