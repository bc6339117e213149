// The single-vehicle planner on the obstacles near its path; see
// include/slung/plan/near_obstacles.hpp.
#include "slung/plan/near_obstacles.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slung/geometry/shapes.hpp"
#include "slung/plan/safety.hpp"

namespace slung::plan {
namespace {
// Beyond the relevance radius, for the states between the checked substeps (which move less than
// this: 5 m/s for 0.01 s) and |q| off the cable length by rounding.
constexpr double kPad = 0.1;
}  // namespace

// ---- relevance ----------------------------------------------------------------------------------

double relevance_radius(const Scenario& sc, double o_min, double o_max, double tr_min, double tr_max) {
  const double l = sc.cable.length;
  const double rs[3] = {sc.vehicle.radius, sc.cable.radius, sc.load.radius};
  const double hs[3] = {0.5 * sc.vehicle.height, 0.5 * l, sc.load.radius};
  const double offset[3] = {0.5 * l, 0.0, 0.5 * l};  // body centre from the cable's midpoint
  double g[3];
  relevance_distances(rs, hs, sc.planner.minkowski, sc.planner.near_active, o_min, o_max, tr_min, tr_max, g);
  double R = 0.0;
  for (int b = 0; b < 3; ++b) R = std::max(R, offset[b] * 1.01 + g[b]);
  return R;
}

// ---- the near set -------------------------------------------------------------------------------

struct NearObstacles::Class {
  double radius = 0.0;             // the largest relevance radius of the class [m]
  std::vector<int> ids;            // obstacles, by index into sc.obstacles
  std::vector<double> reach;       // their relevance radii
  std::unique_ptr<map::PointMap> index;  // their ellipsoids' centres
};

struct NearObstacles::Candidate {
  bool taken = false;
  std::unique_ptr<SafetyModel> model;  // the planner's constraints of this obstacle alone
};

NearObstacles::NearObstacles(const Scenario& sc) : sc_(sc) {
  one_ = sc;  // copies the primitives once; cleared below
  one_.obstacles.clear();
  one_.point_map.reset();
  if (sc.point_map) runs_ = sc.point_map->obstacles(sc.map.block_size);
  const std::size_t n = sc.obstacles.size() + runs_.size();
  cand_.resize(n);
  double z_lo = 0.0, z_hi = 0.0;
  flight_slab(sc, z_lo, z_hi);
  // Relevance radius of each obstacle from its planner ellipsoid (semi-axes + margin), then one
  // index per class of radii (doubling), so that a query asks each class for its own radius.
  std::vector<Vec3> centre(n);
  std::vector<double> reach(n);
  for (std::size_t i = 0; i < n; ++i) {
    const geometry::Ellipsoid e = geometry::enclosing_ellipsoid(obstacle(i), z_lo, z_hi);
    const Eigen::SelfAdjointEigenSolver<Mat3> es(e.shape, Eigen::EigenvaluesOnly);
    const Vec3 o = (es.eigenvalues().cwiseMax(0.0).cwiseSqrt().array() + sc.planner.margin).square();
    centre[i] = e.center;
    reach[i] = relevance_radius(sc, o.minCoeff(), o.maxCoeff(), o.sum(), o.sum());
  }
  std::vector<std::vector<int>> by_class;
  std::vector<double> class_r;
  for (std::size_t i = 0; i < n; ++i) {
    const int c = std::max(0, static_cast<int>(std::ceil(std::log2(std::max(reach[i], 1e-3) / 0.5))));
    if (static_cast<int>(by_class.size()) <= c) {
      by_class.resize(c + 1);
      class_r.resize(c + 1, 0.0);
    }
    by_class[c].push_back(static_cast<int>(i));
    class_r[c] = std::max(class_r[c], reach[i]);
  }
  for (std::size_t c = 0; c < by_class.size(); ++c) {
    if (by_class[c].empty()) continue;
    Class cl;
    cl.radius = class_r[c];
    cl.ids = by_class[c];
    std::vector<Vec3> pts;
    for (int i : cl.ids) {
      pts.push_back(centre[i]);
      cl.reach.push_back(reach[i]);
    }
    cl.index = std::make_unique<map::PointMap>(std::move(pts), 0.0, "obstacles", "primitives");
    classes_.push_back(std::move(cl));
  }
}

NearObstacles::~NearObstacles() = default;

double NearObstacles::min_constraint(std::size_t i, const State& x) {
  Candidate& cand = cand_[i];
  if (!cand.model) {
    one_.obstacles.assign(1, obstacle(i));
    cand.model = std::make_unique<SafetyModel>(one_, one_.planner);
    one_.obstacles.clear();
  }
  c_.resize(static_cast<std::size_t>(cand.model->num_state()));
  cand.model->state_constraints(x, c_.data(), nullptr);
  return std::min({c_[0], c_[1], c_[2]});
}

int NearObstacles::gather(const State& x_in, double below) {
  State x = x_in;
  x.tail<2>().setZero();  // the first-order model's upright axis (the time-delay tail: no force)
  const Vec3 mid = x.segment<3>(model::Idx::xL) + 0.5 * x.segment<3>(model::Idx::q);
  int added = 0;
  for (const Class& cl : classes_) {
    buf_.clear();
    cl.index->points_within(mid, cl.radius + kPad, buf_);
    for (std::size_t k : buf_) {
      const auto i = static_cast<std::size_t>(cl.ids[k]);
      if (cand_[i].taken || (cl.index->points()[k] - mid).norm() > cl.reach[k] + kPad) continue;
      if (min_constraint(i, x) > below) continue;
      cand_[i].taken = true;
      ++(i < sc_.obstacles.size() ? taken_prim_ : taken_runs_);
      ++added;
    }
  }
  return added;
}

Scenario NearObstacles::planning_scenario() const {
  Scenario ps = one_;
  ps.obstacles.clear();
  for (std::size_t i = 0; i < cand_.size(); ++i)
    if (cand_[i].taken) ps.obstacles.push_back(obstacle(i));
  return ps;
}

template <class M>
Plan plan_to_goal_near(const Scenario& sc, const State& x0, const Vec3& goal_load, Scenario* planning, int max_rounds) {
  if (!sc.point_map && sc.obstacles.size() <= kNearObstaclesFrom) {
    if (planning) *planning = sc;
    return plan_to_goal<M>(sc, x0, goal_load);
  }
  NearObstacles near(sc);
  // The first guess: along the straight line, hovering (wider: the plan bends around it).
  {
    const M mdl = M::from(sc);
    const int n = std::max(2, static_cast<int>(std::ceil((goal_load - sc.start_load).norm() / 0.05)));
    for (int i = 0; i <= n; ++i)
      near.gather(mdl.rest_state(sc.start_load + (goal_load - sc.start_load) * (static_cast<double>(i) / n)),
                  3.0 * kGatherBelow);
  }
  Plan p;
  Scenario ps;
  int rounds = 0;
  for (;;) {
    ++rounds;
    ps = near.planning_scenario();
    p = plan_to_goal<M>(ps, x0, goal_load);
    if (!p.valid() || rounds >= max_rounds) break;
    // Every constraint substep of the plan (planner.constraint_substep; the RK4 step split into
    // as many parts): what is near and not yet in the set.
    int added = 0;
    const M mdl = M::from(ps);
    const int sub = std::max(1, static_cast<int>(std::ceil(p.dt / sc.planner.constraint_substep - 1e-9)));
    for (std::size_t k = 0; k < p.x.size(); ++k) {
      State x = p.x[k];
      for (int s = 0; s < (k < p.u.size() ? sub : 1); ++s) {
        added += near.gather(x);
        if (k >= p.u.size()) break;
        State next;
        mdl.step(x, p.u[k], p.dt / sub, next);
        x = next;
      }
    }
    if (added == 0) break;
  }
  std::string what;
  if (!sc.obstacles.empty()) what = fmt::format("{} of {} obstacles", near.primitives(), sc.obstacles.size());
  if (sc.point_map)
    what += fmt::format("{}{} of the map's {} obstacles", what.empty() ? "" : " and ", near.blocks(), near.map_boxes());
  p.info.message += fmt::format(" (planned on the {} near the path, {} solve{})", what, rounds, rounds == 1 ? "" : "s");
  if (planning) *planning = std::move(ps);
  return p;
}

template Plan plan_to_goal_near<model::SlungFirstOrder>(const Scenario&, const State&, const Vec3&, Scenario*, int);
template Plan plan_to_goal_near<model::SlungTimeDelay>(const Scenario&, const State&, const Vec3&, Scenario*, int);

}  // namespace slung::plan
