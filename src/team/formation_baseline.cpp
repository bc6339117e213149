// Formation-control baseline (seed 4.2.4, after its ref. [45]); see
// include/slung/team/formation_baseline.hpp and docs/team_control.md.
#include "slung/team/formation_baseline.hpp"
#include "slung/core/timing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/sim/attitude_controller.hpp"

namespace slung::team {

namespace {

using Clock = std::chrono::steady_clock;
using Vec2 = Eigen::Vector2d;
using SpMat = Eigen::SparseMatrix<double>;
using Trip = Eigen::Triplet<double>;


// Candidate unit directions on the circle.
std::vector<Vec2> directions(int m) {
  std::vector<Vec2> d;
  d.reserve(static_cast<std::size_t>(m));
  for (int k = 0; k < m; ++k) {
    const double a = 2.0 * M_PI * k / m;
    d.emplace_back(std::cos(a), std::sin(a));
  }
  return d;
}

double min_dot(const std::vector<Vec2>& pts, const Vec2& n) {
  double m = kInf;
  for (const auto& p : pts) m = std::min(m, n.dot(p));
  return m;
}

}  // namespace

double horizontal_support(const Obstacle& ob, const Vec2& n, double z_lo, double z_hi) {
  switch (ob.shape) {
    case Obstacle::Shape::Box: {
      if (ob.max.z() < z_lo || ob.min.z() > z_hi) return -kInf;
      return (n.x() > 0 ? ob.max.x() : ob.min.x()) * n.x() + (n.y() > 0 ? ob.max.y() : ob.min.y()) * n.y();
    }
    case Obstacle::Shape::Cylinder: {
      if (ob.z_max < z_lo || ob.z_min > z_hi) return -kInf;
      return ob.center.head<2>().dot(n) + ob.radius;
    }
    case Obstacle::Shape::Ellipsoid: {
      // yaw about z only: the cross-section at height z is the equator ellipse scaled by
      // s(z) = sqrt(1 - ((z - c_z) / a_z)^2), largest at the band point closest to c_z.
      const double z = std::clamp(ob.center.z(), z_lo, z_hi);
      const double u = (z - ob.center.z()) / ob.semi_axes.z();
      const double s2 = 1.0 - u * u;
      if (!(s2 > 0.0)) return -kInf;
      const double c = std::cos(ob.yaw), s = std::sin(ob.yaw);
      const Vec2 nb(c * n.x() + s * n.y(), -s * n.x() + c * n.y());  // n in the body frame
      const double w = std::hypot(ob.semi_axes.x() * nb.x(), ob.semi_axes.y() * nb.y());
      return ob.center.head<2>().dot(n) + std::sqrt(s2) * w;
    }
  }
  return -kInf;
}

FormationBaselineSummary FormationBaselineResult::summary() const {
  FormationBaselineSummary s;
  s.method = "x-y QP per [45]: jerk/snap cost, leash, separating planes, obstacle half-planes";
  s.status = status;
  s.message = message;
  s.max_offset_m = max_offset;
  s.separation_m = separation;
  s.obstacle_planes = obstacle_planes;
  s.cable_planes = cable_planes;
  s.nominal_plane_violations = nominal_plane_violations;
  s.min_nominal_plane_margin_m = min_nominal_plane_margin;
  s.min_nominal_separation_m = min_nominal_separation;
  s.cost = cost;
  s.cost_order = cost_order;
  s.max_load_force_residual_n = max_load_force_residual;
  s.rms_load_force_residual_n = rms_load_force_residual;
  s.qp_iterations = qp.iterations;
  s.qp_ms = qp.solve_ms;
  s.build_ms = build_ms;
  s.total_ms = total_ms;
  return s;
}

FormationBaselineResult formation_baseline(const Scenario& sc, const TeamPlanResult& plan,
                                           const FormationBaselineSettings& st) {
  const auto t_start = Clock::now();
  if (!plan.ok()) throw InvalidInput("plan", "formation baseline needs a solved team plan");
  const Trajectory& nom = plan.result.trajectory;
  const bernstein::PiecewiseBernstein& load = plan.load.trajectory;
  const int n = static_cast<int>(nom.vehicles.size());
  if (n < 2 || nom.size() < 2 || load.dim() != 3) throw InvalidInput("plan", "formation baseline needs a team plan");
  const int dv = st.degree, r = st.cost_order;
  if (dv < 2 * r - 1 || dv > 20) throw InvalidInput("formation.degree", fmt::format("must be in [2 r - 1, 20], got {}", dv));
  if (r < 1 || st.continuity_order < 0 || st.continuity_order >= dv || st.boundary_order < 1 ||
      st.boundary_order >= dv)
    throw InvalidInput("formation", "cost/continuity/boundary orders out of range");
  const double l = sc.cable.length;
  const double r_max = st.max_offset > 0 ? st.max_offset : l * std::cos(plan.bounds.beta_min);
  if (!(r_max < l)) throw InvalidInput("formation.max_offset", fmt::format("must be < the cable length {}, got {}", l, r_max));
  const double d_sep = sc.team.min_separation + st.separation_margin;
  const double rv = sc.vehicle.radius + st.clearance_margin;

  bernstein::PiecewiseLayout lay;
  lay.segments = load.segments();
  lay.degree = dv;
  lay.segment_duration = load.layout().segment_duration;
  const int nB = lay.segments, nc = dv + 1, N = lay.coeffs_per_axis();
  const double Tseg = lay.segment_duration;
  const int dL = load.degree(), D = std::max(dv, dL);
  const Eigen::MatrixXd Ev = bernstein::elevation_matrix(dv, D - dv);   // (D+1) x (dv+1)
  const Eigen::MatrixXd EL = bernstein::elevation_matrix(dL, D - dL);   // (D+1) x (dL+1)
  auto var = [&](int i, int a, int k, int j) { return (2 * i + a) * N + k * nc + j; };
  const int nvar = 2 * n * N;
  ConvexProblem qp(nvar);

  FormationBaselineResult out;
  out.max_offset = r_max;
  out.separation = d_sep;
  out.cost_order = r;

  // ---- objective: sum_i int |p_i,xy^(r)|^2 dt (1/2 x'Px with P = 2 H) ----
  const SpMat H = bernstein::cost_hessian(lay, r);
  // Unscaled: the cost is O(1..10) in SI units on the team examples, which suits the solver's
  // absolute and relative gap tolerances (scaling it by 1/max|H| left the gap stuck at ~1e-5).
  const double wcost = 1.0;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a) qp.add_hessian(H, var(i, a, 0, 0), 2.0 * wcost);

  // ---- boundary (formation at rest) and continuity ----
  const bernstein::LinearConstraints cont = bernstein::continuity_constraints(lay, st.continuity_order);
  for (int i = 0; i < n; ++i) {
    const Vec3 p0 = nom.vehicles[static_cast<std::size_t>(i)].position.front();
    const Vec3 pf = nom.vehicles[static_cast<std::size_t>(i)].position.back();
    for (int a = 0; a < 2; ++a) {
      Eigen::VectorXd s0 = Eigen::VectorXd::Zero(st.boundary_order + 1), sf = s0;
      s0(0) = p0(a);
      sf(0) = pf(a);
      const bernstein::LinearConstraints bc = bernstein::boundary_constraints(lay, s0, sf);
      qp.add_equalities(bc.A, bc.b, var(i, a, 0, 0));
      if (cont.A.rows() > 0) qp.add_equalities(cont.A, cont.b, var(i, a, 0, 0));
    }
  }

  // ---- leash: |Ev c_i^k - EL c_L^k|_j <= r_max for every elevated control point j ----
  for (int k = 0; k < nB; ++k) {
    const Eigen::MatrixXd cl = EL * load.segment_control_points(k);  // (D+1) x 3
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= D; ++j) {
        std::vector<Trip> tr;
        for (int m = 0; m < nc; ++m) {
          if (Ev(j, m) == 0.0) continue;
          tr.emplace_back(1, m, Ev(j, m));       // x part (columns 0..N-1 relative to var(i,0,k,0))
          tr.emplace_back(2, N + m, Ev(j, m));   // y part
        }
        SpMat A(3, N + nc);
        A.setFromTriplets(tr.begin(), tr.end());
        Eigen::VectorXd b(3);
        b << r_max, cl(j, 0), cl(j, 1);
        qp.add_second_order_cone(A, b, var(i, 0, k, 0));  // (r_max, c_L - E c) in the SOC
      }
  }

  // ---- nominal samples per segment ----
  const std::vector<Vec2> dirs = directions(st.direction_samples);
  const double dt_plan = nom.t[1] - nom.t[0];
  const int stride = std::max(1, static_cast<int>(std::lround(st.nominal_dt / dt_plan)));
  auto segment_samples = [&](int k) {
    std::vector<std::size_t> idx;
    for (std::size_t s = 0; s < nom.size(); ++s) {
      const double t = nom.t[s];
      if (t < k * Tseg - 1e-9 || t > (k + 1) * Tseg + 1e-9) continue;
      if (s % static_cast<std::size_t>(stride) == 0 || t > (k + 1) * Tseg - 1e-9 || t < k * Tseg + 1e-9) idx.push_back(s);
    }
    return idx;
  };

  // ---- pairwise separation (relative corridors from the plan's formation) ----
  for (int k = 0; k < nB; ++k) {
    const auto idx = segment_samples(k);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        std::vector<Vec2> d;
        for (std::size_t s : idx)
          d.push_back((nom.vehicles[static_cast<std::size_t>(i)].position[s] - nom.vehicles[static_cast<std::size_t>(j)].position[s]).head<2>());
        Vec2 best = dirs[0];
        double bm = -kInf;
        for (const auto& u : dirs) {
          const double m = min_dot(d, u);
          if (m > bm) bm = m, best = u;
        }
        out.min_nominal_separation = std::min(out.min_nominal_separation, bm);
        for (int m = 0; m < nc; ++m)
          qp.add_range({{var(i, 0, k, m), best.x()}, {var(i, 1, k, m), best.y()}, {var(j, 0, k, m), -best.x()},
                        {var(j, 1, k, m), -best.y()}},
                       d_sep, kInf);
      }
  }

  // ---- obstacles: a vertical half-plane per segment, vehicle and obstacle ----
  for (int k = 0; k < nB; ++k) {
    const auto idx = segment_samples(k);
    double zl_lo = kInf, zl_hi = -kInf;
    std::vector<Vec2> lp;
    for (std::size_t s : idx) {
      zl_lo = std::min(zl_lo, nom.load_position[s].z());
      zl_hi = std::max(zl_hi, nom.load_position[s].z());
      lp.push_back(nom.load_position[s].head<2>());
    }
    const double zmin_v = zl_lo + std::sqrt(l * l - r_max * r_max) - sc.vehicle.radius, zmax_v = zl_hi + l + sc.vehicle.radius;
    const double zmin_c = zl_lo, zmax_c = zl_hi + l;
    const Eigen::MatrixXd cl = EL * load.segment_control_points(k);
    for (int i = 0; i < n; ++i) {
      std::vector<Vec2> vp;
      for (std::size_t s : idx) vp.push_back(nom.vehicles[static_cast<std::size_t>(i)].position[s].head<2>());
      for (const auto& ob : sc.obstacles) {
        // max-margin direction: vehicle points clear by rv, load points clear by the cable radius
        Vec2 best_v = dirs[0], best_c = dirs[0];
        double mv = -kInf, mc = -kInf;
        bool relevant = false;
        for (const auto& u : dirs) {
          const double hv = horizontal_support(ob, u, zmin_v, zmax_v);  // obstacle in u . x <= hv
          if (hv == -kInf) continue;
          relevant = true;
          const double bv = hv + rv;  // u . p >= bv: p clear of the obstacle by rv
          const double marg_v = min_dot(vp, u) - bv;
          const double hc = horizontal_support(ob, u, zmin_c, zmax_c);
          const double bc = hc == -kInf ? -kInf : hc + sc.cable.radius;
          const double marg_c = std::min(marg_v, min_dot(lp, u) - bc);
          if (marg_v > mv) mv = marg_v, best_v = u;
          if (marg_c > mc) mc = marg_c, best_c = u;
        }
        if (!relevant) continue;
        const bool cable = mc >= 0.0;
        const Vec2 u = cable ? best_c : best_v;
        double b = horizontal_support(ob, u, zmin_v, zmax_v) + rv;
        if (cable) {
          const double hc = horizontal_support(ob, u, zmin_c, zmax_c);
          if (hc != -kInf) b = std::max(b, hc + sc.cable.radius);
        }
        // redundant: the leash alone keeps every vehicle control point on the free side
        double lmin = kInf;
        for (int j = 0; j <= D; ++j) lmin = std::min(lmin, u.dot(cl.row(j).head<2>().transpose()));
        if (lmin - r_max >= b) continue;
        ++out.obstacle_planes;
        if (cable) ++out.cable_planes;
        if (min_dot(vp, u) < b) ++out.nominal_plane_violations;
        out.min_nominal_plane_margin = std::min(out.min_nominal_plane_margin, min_dot(vp, u) - b);
        for (int m = 0; m < nc; ++m) qp.add_range({{var(i, 0, k, m), u.x()}, {var(i, 1, k, m), u.y()}}, b, kInf);
      }
    }
  }

  // ---- world bounds ----
  if (sc.world.has_bounds)
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 2; ++a)
        for (int c = 0; c < N; ++c)
          qp.add_bounds(var(i, a, 0, c), sc.world.lower(a) + sc.vehicle.radius, sc.world.upper(a) - sc.vehicle.radius);

  out.build_ms = ms_since(t_start);
  out.qp = qp.solve(st.qp);
  if (!out.qp.ok()) {
    out.status = out.qp.status;
    out.message = fmt::format("formation baseline QP: {} ({})", to_string(out.qp.status), out.qp.message);
    out.total_ms = ms_since(t_start);
    return out;
  }
  out.cost = out.qp.objective / wcost;
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd cp(N, 2);
    for (int a = 0; a < 2; ++a) cp.col(a) = out.qp.x.segment(var(i, a, 0, 0), N);
    out.xy.emplace_back(lay, cp);
  }

  // ---- sampled trajectory: altitude from the cable length, static tension shares ----
  const double m = sc.vehicle.mass, g = sc.gravity;
  std::vector<bernstein::PiecewiseBernstein> dl = {load, load.derivative(1), load.derivative(2)};
  std::vector<std::vector<bernstein::PiecewiseBernstein>> dp(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    dp[static_cast<std::size_t>(i)] = {out.xy[static_cast<std::size_t>(i)], out.xy[static_cast<std::size_t>(i)].derivative(1),
                                       out.xy[static_cast<std::size_t>(i)].derivative(2)};
  Trajectory& tr = out.trajectory;
  tr.vehicles.resize(static_cast<std::size_t>(n));
  tr.cables.resize(static_cast<std::size_t>(n));
  std::vector<Vec3> q(static_cast<std::size_t>(n)), pos(q), vel(q), acc(q);
  double res2 = 0.0;
  for (std::size_t s = 0; s < nom.size(); ++s) {
    const double t = nom.t[s];
    const Vec3 xl = dl[0].evaluate3(t), vl = dl[1].evaluate3(t), al = dl[2].evaluate3(t);
    tr.t.push_back(t);
    tr.load_position.push_back(xl);
    tr.load_velocity.push_back(vl);
    double sum_qz = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const Vec2 p = dp[iu][0].evaluate(t), v = dp[iu][1].evaluate(t), a = dp[iu][2].evaluate(t);
      const Vec2 o = p - xl.head<2>(), od = v - vl.head<2>(), odd = a - al.head<2>();
      const double w = std::sqrt(std::max(1e-12, l * l - o.squaredNorm()));
      const double wd = -o.dot(od) / w;
      const double wdd = -(od.squaredNorm() + o.dot(odd)) / w - o.dot(od) * o.dot(od) / (w * w * w);
      pos[iu] = Vec3(p.x(), p.y(), xl.z() + w);
      vel[iu] = Vec3(v.x(), v.y(), vl.z() + wd);
      acc[iu] = Vec3(a.x(), a.y(), al.z() + wdd);
      q[iu] = Vec3(o.x(), o.y(), w) / l;
      sum_qz += q[iu].z();
    }
    const double T = sc.load.mass * g / sum_qz;  // static shares
    Vec3 Tsum = Vec3::Zero();
    for (int i = 0; i < n; ++i) Tsum += T * q[static_cast<std::size_t>(i)];
    // what the load equation m_L a_L = sum T_i - m_L g e3 would need but the shares do not give
    const double res = (Tsum - sc.load.mass * (al + g * Vec3::UnitZ())).norm();
    out.max_load_force_residual = std::max(out.max_load_force_residual, res);
    res2 += res * res;
    for (int i = 0; i < n; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      auto& v = tr.vehicles[iu];
      const Vec3 Ti = T * q[iu];
      const Vec3 F = m * (acc[iu] + g * Vec3::UnitZ()) + Ti;  // seed (3.1), vehicle equation
      double roll_t = 0.0, pitch_t = 0.0;
      sim::tilt_from_direction(F / F.norm(), roll_t, pitch_t);
      v.position.push_back(pos[iu]);
      v.velocity.push_back(vel[iu]);
      v.attitude.push_back(sim::quat_from_zyx(roll_t, pitch_t, 0.0));
      v.thrust.push_back(F.norm());
      tr.cables[iu].tension.push_back(Ti);
    }
  }
  out.rms_load_force_residual = std::sqrt(res2 / static_cast<double>(std::max<std::size_t>(1, nom.size())));
  out.status = Status::Solved;
  out.message = fmt::format("solved: {} obstacle planes ({} keep the cable clear), {} QP iterations",
                            out.obstacle_planes, out.cable_planes, out.qp.iterations);
  out.total_ms = ms_since(t_start);
  return out;
}

}  // namespace slung::team
