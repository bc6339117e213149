// Tension histories, seed Section 3.3. See include/slung/team/tension.hpp and docs/team_tension.md.
#include "slung/team/tension.hpp"
#include "slung/core/timing.hpp"
#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <exception>
#include <array>
#include <atomic>
#include <chrono>
#include <optional>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/core/parallel.hpp"
#include "slung/core/random.hpp"
#include "slung/geometry/shapes.hpp"

namespace slung::team {
namespace {

using Clock = std::chrono::steady_clock;
using bernstein::PiecewiseBernstein;
using bernstein::PiecewiseLayout;
using SpMat = Eigen::SparseMatrix<double>;

Vec3 unit_dir(double azimuth, double elevation) {
  return Vec3(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
}

// The wedge (alpha_g <= azimuth < alpha_g+1) of a sector with nv equally spaced vertices.
int wedge_of(double azimuth, int nv) {
  const double a = std::fmod(std::fmod(azimuth, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
  return std::min(nv - 1, static_cast<int>(std::floor(a / (2 * M_PI / nv))));
}

int first_degree(int load_degree, int tension_degree) { return std::max(load_degree - 2, tension_degree); }

void validate(const TensionInput& in, const TensionSettings& st) {
  const int n = in.vehicles;
  if (n < 2) throw InvalidInput("vehicles.count", fmt::format("the team needs at least 2 vehicles, got {}", n));
  if (in.load.dim() != 3) throw InvalidInput("tension.load", "load trajectory must be 3-dimensional");
  if (in.load.degree() < 2) throw InvalidInput("tension.load", "load trajectory degree must be >= 2");
  if (!(in.load_mass > 0)) throw InvalidInput("load.mass", "must be positive");
  if (!(in.cable_length > 0)) throw InvalidInput("cable.length", "must be positive");
  if (!(in.bounds.tension_max > in.bounds.tension_min) || !(in.bounds.tension_min > 0))
    throw InvalidInput("tension.bounds", fmt::format("need 0 < T_min < T_max, got [{}, {}]", in.bounds.tension_min,
                                                     in.bounds.tension_max));
  if (static_cast<int>(in.start_tension.size()) != n || static_cast<int>(in.goal_tension.size()) != n)
    throw InvalidInput("tension.boundary", "start_tension and goal_tension need one entry per vehicle");
  if (st.degree < st.cost_order || st.degree < 2 * st.boundary_order + 1)
    throw InvalidInput("team_planner.tension_degree", fmt::format("degree {} too low", st.degree));
  if (st.sector_vertices < 3)
    throw InvalidInput(settings::key_of(&TeamPlannerSettings::sector_vertices),
                       fmt::format("must be >= 3, got {}", st.sector_vertices));
  if (st.samples < 0) throw InvalidInput(settings::key_of(&TeamPlannerSettings::samples), "must be >= 0");
}

// ---- the soft-waypoint KKT map of Algorithm 5 ---------------------------------------------------
// For one axis: c = G w + F b, where w are the n_B - 1 interior joint waypoints and b the
// boundary values [T(0), T'(0).., T(tf), T'(tf)..] followed by zeros (continuity).
struct WaypointFit {
  Eigen::MatrixXd G;   // N x (n_B - 1)
  Eigen::MatrixXd F;   // N x n_boundary (start then end values, derivatives zero)
  Eigen::MatrixXd H;   // dense cost Hessian c' H c = int |T^(4)|^2
};

WaypointFit make_waypoint_fit(const PiecewiseLayout& lay, const TensionSettings& st) {
  const int N = lay.coeffs_per_axis();
  const int nw = lay.segments - 1;
  const int nb = st.boundary_order + 1;
  Eigen::VectorXd s0 = Eigen::VectorXd::Zero(nb), s1 = Eigen::VectorXd::Zero(nb);
  const auto bc = bernstein::boundary_constraints(lay, s0, s1);
  const auto cc = bernstein::continuity_constraints(lay, st.continuity_order);
  const auto all = bernstein::stack(bc, cc);
  const Eigen::MatrixXd A = Eigen::MatrixXd(all.A);
  const int m = static_cast<int>(A.rows());
  Eigen::MatrixXd H = Eigen::MatrixXd(bernstein::cost_hessian(lay, st.cost_order));
  Eigen::MatrixXd Mw = Eigen::MatrixXd::Zero(nw, N);  // joint values: last control point of segment k
  for (int k = 0; k < nw; ++k) Mw(k, lay.index(k, lay.degree)) = 1.0;
  const double w = st.waypoint_weight;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(N + m, N + m);
  K.topLeftCorner(N, N) = 2.0 * (H + w * Mw.transpose() * Mw);
  K.topRightCorner(N, m) = A.transpose();
  K.bottomLeftCorner(m, N) = A;
  // K is nonsingular (H is positive definite on the null space of the independent rows A):
  // partial pivoting, blocked, is ~10x faster than full pivoting here and agrees with it to
  // ~1e-11 relative (measured on team_cluttered and six-vehicle scenes).
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(K);
  // rhs = [2 w Mw' wpt; b]; b: first bc rows (start values, end values), rest zero.
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(N + m, nw + 2 * nb);
  R.topLeftCorner(N, nw) = 2.0 * w * Mw.transpose();
  // boundary_constraints rows: documented order p^(eta)(0) for eta..., then p^(eta)(tf). Identify by
  // solving with unit boundary vectors instead of assuming the row order.
  WaypointFit fit;
  fit.H = H;
  const Eigen::MatrixXd sol_w = lu.solve(R.leftCols(nw));
  fit.G = sol_w.topRows(N);
  fit.F.resize(N, 2 * nb);
  for (int e = 0; e < 2 * nb; ++e) {
    Eigen::VectorXd a0 = Eigen::VectorXd::Zero(nb), a1 = Eigen::VectorXd::Zero(nb);
    (e < nb ? a0 : a1)(e % nb) = 1.0;
    const auto bce = bernstein::boundary_constraints(lay, a0, a1);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(N + m);
    rhs.segment(N, bce.b.size()) = bce.b;
    fit.F.col(e) = lu.solve(rhs).head(N);
  }
  return fit;
}

// Control points of T_1 for all segments given the other vehicles' control point matrices.
Eigen::MatrixXd first_tension_all(const PiecewiseBernstein& load, const std::vector<Eigen::MatrixXd>& others,
                                  const PiecewiseLayout& lay_t, double mL, double g) {
  const int nB = load.segments();
  const int d1 = first_degree(load.degree(), lay_t.degree);
  Eigen::MatrixXd out(nB * (d1 + 1), 3);
  for (int k = 0; k < nB; ++k) {
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(lay_t.degree + 1, 3);
    for (const auto& o : others) sum += o.middleRows(lay_t.index(k, 0), lay_t.degree + 1);
    out.middleRows(k * (d1 + 1), d1 + 1) = first_tension_control_points(
        load.segment_control_points(k), sum, mL, g, load.layout().segment_duration);
  }
  return out;
}

// ---- collision checks of candidate histories (Algorithm 5, line 23) -----------------------------
struct CheckContext {
  const TensionInput* in = nullptr;
  double tension_min = 0.0, tension_max = 0.0, separation = 0.0;  // with the SOCP's margins
  std::vector<double> times;
  std::vector<Vec3> load_pos;
  std::vector<std::vector<int>> near;  // obstacles within reach of the team at each time
  std::vector<char> map_near;          // the map within reach of the team at each time
};

CheckContext make_check_context(const TensionInput& in, const TensionSettings& st) {
  const double dt = st.check_dt;
  CheckContext c;
  c.in = &in;
  c.tension_min = in.bounds.tension_min * (1.0 + st.tension_margin);
  c.tension_max = in.bounds.tension_max * (1.0 - st.tension_margin);
  c.separation = in.min_separation + st.separation_margin;
  const double tf = in.load.duration();
  const int steps = std::max(1, static_cast<int>(std::ceil(tf / dt)));
  const double reach = in.cable_length + in.vehicle_radius + 0.1;
  for (int s = 0; s <= steps; ++s) {
    const double t = std::min(tf, s * dt);
    c.times.push_back(t);
    const Vec3 p = in.load.evaluate3(t);
    c.load_pos.push_back(p);
    std::vector<int> nb;
    for (int o = 0; o < static_cast<int>(in.obstacles.size()); ++o)
      if (geometry::signed_distance(in.obstacles[o], p) < reach) nb.push_back(o);
    c.near.push_back(std::move(nb));
    c.map_near.push_back(in.map && in.map->any_within(p, reach + in.map->radius()) ? 1 : 0);
  }
  return c;
}

// True when every vehicle/cable is clear, vehicles are separated and tensions are in bounds.
bool candidate_feasible(const CheckContext& c, const std::vector<PiecewiseBernstein>& T) {
  const auto& in = *c.in;
  const int n = static_cast<int>(T.size());
  const double l = in.cable_length;
  std::vector<Vec3> x(static_cast<std::size_t>(n));
  for (std::size_t s = 0; s < c.times.size(); ++s) {
    const Vec3& xL = c.load_pos[s];
    for (int i = 0; i < n; ++i) {
      const Vec3 Ti = T[i].evaluate3(c.times[s]);
      const double Tn = Ti.norm();
      if (!(Tn >= c.tension_min && Tn <= c.tension_max) || Ti.z() <= 0) return false;
      if (Ti.z() < Tn * std::sin(in.bounds.beta_min) - 1e-9) return false;
      x[i] = xL + l * Ti / Tn;
      for (int o : c.near[s]) {
        const auto& ob = in.obstacles[o];
        if (geometry::signed_distance(ob, x[i]) < in.vehicle_radius) return false;
        if (geometry::segment_signed_distance(ob, xL, x[i], 0.05) < in.cable_radius) return false;
      }
      if (c.map_near[s] && !map_clear(*in.map, xL, x[i], in.vehicle_radius, in.cable_radius)) return false;
      for (int j = 0; j < i; ++j)
        if ((x[i] - x[j]).norm() < c.separation) return false;
    }
  }
  return true;
}

double history_cost(const std::vector<PiecewiseBernstein>& T, int order) {
  double J = 0.0;
  for (std::size_t i = 1; i < T.size(); ++i) {
    const SpMat H = bernstein::cost_hessian(T[i].layout(), order);
    for (int a = 0; a < 3; ++a) {
      const Eigen::VectorXd c = T[i].control_points().col(a);
      J += 0.5 * c.dot(H * c);  // J_T of seed (3.5)
    }
  }
  return J;
}

// ---- Algorithm 5 ------------------------------------------------------------------------------
struct SamplingOutcome {
  std::vector<PiecewiseBernstein> best;  // all vehicles
  bool feasible = false;
  int improving = 0;
  double cost = kInf;
};

// ---- sampling centres fitted to the sectors ----------------------------------------------------
// The formation at every interior joint: the start directions rotated about z by dpsi and tilted
// to a common elevation beta (tension magnitude m_L g / (n sin beta), T_1 from the load equation
// at the joint). A Viterbi pass over a (dpsi, beta) grid picks, per joint, the state that keeps
// every direction inside the sectors of both adjacent segments (with an angular margin), the
// tensions inside the (shrunk) bounds and the vehicles separated, closest to the start formation
// and smooth from joint to joint. Where no state satisfies everything the least-violating one is
// taken. This is what lets the team shrink (raise beta) or rotate where a sector is narrow.
struct FormationFit {
  std::vector<double> dpsi, beta;  // per interior joint
  std::vector<double> violation;   // 0 = all fit conditions hold
};

FormationFit fit_formation(const TensionInput& in, const TensionSettings& st, const PiecewiseLayout& lay,
                           const std::vector<SafeFlightSector>& sectors, const std::vector<Vec3>& joint_acc) {
  const int n = in.vehicles;
  const int nw = lay.segments - 1;
  const double Tz = in.load_mass * in.gravity / n;
  std::vector<double> az0(n);
  double beta0 = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3& T = in.start_tension[i];
    az0[i] = std::atan2(T.y(), T.x());
    beta0 += std::asin(std::clamp(T.z() / T.norm(), -1.0, 1.0)) / n;
  }
  const int P = static_cast<int>(sectors.size()) / lay.segments;  // sector parts per segment
  const double margin_angle = st.fit_sector_margin;
  const double sin_margin = std::sin(margin_angle);
  const double Tlo = in.bounds.tension_min * (1.0 + st.fit_margin_factor * st.tension_margin);
  const double Thi = in.bounds.tension_max * (1.0 - st.fit_margin_factor * st.tension_margin);
  const double sep = in.min_separation + st.fit_margin_factor * st.separation_margin;
  const double l = in.cable_length;
  // grid
  std::vector<double> dpsis, betas;
  const double psi_step = st.fit_azimuth_step, psi_range = M_PI / n;  // +-pi/n covers a regular formation
  for (double a = -psi_range; a <= psi_range + 1e-9; a += psi_step) dpsis.push_back(a);
  for (double b = in.bounds.beta_min; b <= in.bounds.beta_max + 1e-9; b += st.sector_dbeta) betas.push_back(b);
  const int S = static_cast<int>(dpsis.size() * betas.size());
  auto state_psi = [&](int s) { return dpsis[s / betas.size()]; };
  auto state_beta = [&](int s) { return betas[s % betas.size()]; };
  std::vector<Vec3> T(n), x(n);
  auto violation = [&](int k, int s) {  // joint k between segments k and k+1
    const double dpsi = state_psi(s), beta = state_beta(s);
    Vec3 sum = Vec3::Zero();
    for (int i = 1; i < n; ++i) {
      T[i] = (Tz / std::sin(beta)) * unit_dir(az0[i] + dpsi, beta);
      sum += T[i];
    }
    T[0] = in.load_mass * (joint_acc[k] + in.gravity * Vec3::UnitZ()) - sum;
    double v = 0.0;
    for (int i = 0; i < n; ++i) {
      const double m = T[i].norm();
      v += std::max(0.0, Tlo - m) / Tlo + std::max(0.0, m - Thi) / Thi;
      const Vec3 d = T[i] / m;
      x[i] = l * d;
      for (int q : {k * P + P - 1, (k + 1) * P}) {  // the parts of the two segments at the joint
        if (sectors[q].free_space) continue;
        // the shared convex sector (measured: fitting to the star-shaped one, which the
        // per-vehicle windows can reach, solved fewer passage scenes)
        for (const auto& h : sectors[q].normals) v += std::max(0.0, sin_margin - h.dot(d));
      }
      for (int j = 0; j < i; ++j) v += std::max(0.0, sep - (x[i] - x[j]).norm()) / l;
    }
    return v;
  };
  const double w_beta = 1.0, w_psi = 0.25, w_step = 4.0, w_viol = 1e3;
  auto state_cost = [&](int s) {
    const double db = state_beta(s) - beta0, dp = state_psi(s);
    return w_beta * db * db + w_psi * dp * dp;
  };
  auto step_cost = [&](int a, int b) {
    const double db = state_beta(a) - state_beta(b), dp = state_psi(a) - state_psi(b);
    return w_step * (db * db + dp * dp);
  };
  // start/goal: the boundary formation (dpsi = 0, beta = beta0), as a virtual state
  auto boundary_cost = [&](int s) {
    const double db = state_beta(s) - beta0, dp = state_psi(s);
    return w_step * (db * db + dp * dp);
  };
  std::vector<std::vector<double>> viol(nw, std::vector<double>(S));
  for (int k = 0; k < nw; ++k)
    for (int s = 0; s < S; ++s) viol[k][s] = violation(k, s);
  std::vector<double> cost(S), next(S);
  std::vector<std::vector<int>> from(nw, std::vector<int>(S, -1));
  for (int s = 0; s < S; ++s) cost[s] = boundary_cost(s) + state_cost(s) + w_viol * viol[0][s];
  for (int k = 1; k < nw; ++k) {
    for (int s = 0; s < S; ++s) {
      double best = kInf;
      int arg = 0;
      for (int p = 0; p < S; ++p) {
        const double c = cost[p] + step_cost(p, s);
        if (c < best) {
          best = c;
          arg = p;
        }
      }
      next[s] = best + state_cost(s) + w_viol * viol[k][s];
      from[k][s] = arg;
    }
    std::swap(cost, next);
  }
  int s = 0;
  double best = kInf;
  for (int q = 0; q < S; ++q)
    if (cost[q] + boundary_cost(q) < best) {
      best = cost[q] + boundary_cost(q);
      s = q;
    }
  FormationFit fit;
  fit.dpsi.resize(nw);
  fit.beta.resize(nw);
  fit.violation.resize(nw);
  for (int k = nw - 1; k >= 0; --k) {
    fit.dpsi[k] = state_psi(s);
    fit.beta[k] = state_beta(s);
    fit.violation[k] = viol[k][s];
    if (k > 0) s = from[k][s];
  }
  return fit;
}

SamplingOutcome sample_tensions(const TensionInput& in, const TensionSettings& st, const PiecewiseLayout& lay,
                                const std::vector<SafeFlightSector>* sectors) {
  const int n = in.vehicles;
  const int nB = lay.segments;
  const int nw = nB - 1;
  const int nb = st.boundary_order + 1;
  const WaypointFit fit = make_waypoint_fit(lay, st);
  const double l = in.cable_length;
  const double Tz = in.load_mass * in.gravity / n;  // xyz_to_T: vertical share m_L g / n

  // Sampling centres: the load trajectory shifted by each vehicle's start offset (Fig. 3.5(a)).
  std::vector<std::vector<Vec3>> centre(n, std::vector<Vec3>(nw));
  std::vector<std::vector<double>> eps(n, std::vector<double>(nw));
  std::vector<Vec3> joint_load(nw);
  for (int k = 0; k < nw; ++k) joint_load[k] = in.load.evaluate3((k + 1) * lay.segment_duration);
  FormationFit ffit;
  if (sectors) {
    std::vector<Vec3> acc(nw);
    for (int k = 0; k < nw; ++k) acc[k] = in.load.evaluate3((k + 1) * lay.segment_duration, 2);
    ffit = fit_formation(in, st, lay, *sectors, acc);
  }
  for (int i = 1; i < n; ++i) {
    const Vec3 off = l * in.start_tension[i].normalized();
    const double az = std::atan2(off.y(), off.x());
    for (int k = 0; k < nw; ++k) {
      centre[i][k] = joint_load[k] + (ffit.beta.empty() ? off : Vec3(l * unit_dir(az + ffit.dpsi[k], ffit.beta[k])));
      double clear = kInf;
      for (const auto& ob : in.obstacles) clear = std::min(clear, geometry::signed_distance(ob, centre[i][k]));
      if (in.map) clear = std::min(clear, in.map->distance(centre[i][k]));
      eps[i][k] = std::clamp(st.c_distance * (clear - in.vehicle_radius), st.min_sampling_radius,
                             st.max_sampling_radius);
    }
  }
  // Per vehicle/axis: boundary contribution c0 = F b, and the quadratic cost in the waypoints.
  struct AxisData {
    Eigen::VectorXd c0;
    Eigen::MatrixXd Q;  // G' H G
    Eigen::VectorXd r;  // 2 G' H c0
    double k0 = 0;
  };
  const Eigen::MatrixXd GtH = fit.G.transpose() * fit.H;
  const Eigen::MatrixXd Q = GtH * fit.G;
  std::vector<std::array<AxisData, 3>> ax(n);
  for (int i = 1; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::VectorXd b = Eigen::VectorXd::Zero(2 * nb);
      b(0) = in.start_tension[i](a);
      b(nb) = in.goal_tension[i](a);
      auto& d = ax[i][a];
      d.c0 = fit.F * b;
      d.Q = Q;
      d.r = 2.0 * GtH * d.c0;
      d.k0 = d.c0.dot(fit.H * d.c0);
    }
  const CheckContext ctx = make_check_context(in, st);

  auto build = [&](const std::vector<Eigen::MatrixXd>& W) {  // W[i]: nw x 3 waypoints
    std::vector<PiecewiseBernstein> T(n);
    std::vector<Eigen::MatrixXd> cps;
    for (int i = 1; i < n; ++i) {
      Eigen::MatrixXd cp(lay.coeffs_per_axis(), 3);
      for (int a = 0; a < 3; ++a) cp.col(a) = fit.G * W[i].col(a) + ax[i][a].c0;
      cps.push_back(cp);
      T[i] = PiecewiseBernstein(lay, cp);
    }
    const int d1 = first_degree(in.load.degree(), lay.degree);
    PiecewiseLayout l1 = lay;
    l1.degree = d1;
    T[0] = PiecewiseBernstein(l1, first_tension_all(in.load, cps, lay, in.load_mass, in.gravity));
    return T;
  };

  // Chunks with their own random streams: the result does not depend on the thread count.
  const int chunks = 8;
  // Until a chunk has found a feasible sample every sample is checked; cap that blind search so
  // a hard scenario cannot take 20000 full checks (the fallback below is then used).
  constexpr int kMaxBlindChecks = 16;
  const int per_chunk = (st.samples + chunks - 1) / chunks;
  std::vector<SamplingOutcome> outcome(chunks);
  // Costs in blocks of kBlock samples: all waypoint columns of the block (one per sample, vehicle
  // and axis) in one matrix, Q times it as one product (J = sum over columns of w' Q w + r' w + k0).
  constexpr int kBlock = 64;
  const int cols = (n - 1) * 3;
  // A chunk's answer is its cheapest feasible sample, provided one of its first kMaxBlindChecks
  // samples is feasible (before that every sample is checked, in order). Checked that way: the
  // blind samples in order until the first feasible one (cost J0), then the samples cheaper than
  // J0 in increasing cost until the first feasible one. The same answer as checking every sample
  // that improves on the best so far, in far fewer checks (team_cluttered: 179 instead of 620),
  // since a feasible sample that a cheaper one supersedes is never checked.
  parallel_for(chunks, st.threads, [&](int ch) {
    std::vector<Eigen::MatrixXd> W(n, Eigen::MatrixXd::Zero(nw, 3));
    Eigen::MatrixXd Wb(nw, kBlock * cols), QW(nw, kBlock * cols);
    std::vector<double> Jb(kBlock);
    Random rng(st.seed, static_cast<std::uint64_t>(ch));  // one stream per chunk
    auto& out = outcome[ch];
    const int count = std::min(per_chunk, st.samples - ch * per_chunk);
    auto check = [&](const Eigen::MatrixXd& Wcols, int c0) {  // the sample at columns c0.. of Wcols
      ++out.improving;
      for (int i = 1; i < n; ++i)
        for (int a = 0; a < 3; ++a) W[i].col(a) = Wcols.col(c0 + (i - 1) * 3 + a);
      auto T = build(W);
      if (!candidate_feasible(ctx, T)) return false;
      out.best = std::move(T);
      out.feasible = true;
      return true;
    };
    std::vector<double> cand_cost;  // samples cheaper than the first feasible one, after it
    Eigen::MatrixXd cand;           // their waypoint columns (cols each)
    int ncand = 0, blind = 0;
    for (int s0 = 0; s0 < count; s0 += kBlock) {
      if (!out.feasible && blind >= kMaxBlindChecks) break;  // nothing later is checked
      const int bs = std::min(kBlock, count - s0);
      for (int b = 0; b < bs; ++b)
        for (int i = 1; i < n; ++i)
          for (int k = 0; k < nw; ++k) {
            const double e = eps[i][k];
            Vec3 p = centre[i][k] + Vec3(rng.uniform(-e, e), rng.uniform(-e, e),
                                         rng.uniform(-st.z_sampling_radius, st.z_sampling_radius));
            Vec3 d = p - joint_load[k];
            if (d.z() < 0.2 * l) d.z() = 0.2 * l;
            const double f = Tz / d.z();  // xyz_to_T
            for (int a = 0; a < 3; ++a) Wb(k, b * cols + (i - 1) * 3 + a) = f * d[a];
          }
      QW.leftCols(bs * cols).noalias() = Q * Wb.leftCols(bs * cols);
      for (int b = 0; b < bs; ++b) {
        double J = 0.0;
        for (int i = 1; i < n; ++i)
          for (int a = 0; a < 3; ++a) {
            const int c = b * cols + (i - 1) * 3 + a;
            const auto& A = ax[i][a];
            J += A.k0 + Wb.col(c).dot(QW.col(c)) + A.r.dot(Wb.col(c));
          }
        Jb[b] = J;
      }
      for (int b = 0; b < bs; ++b) {
        const double J = Jb[b];
        if (!out.feasible) {  // blind phase
          if (blind >= kMaxBlindChecks) break;
          ++blind;
          if (check(Wb, b * cols)) out.cost = J;
          continue;
        }
        if (J >= out.cost) continue;
        if (ncand == cand.cols() / std::max(1, cols)) cand.conservativeResize(nw, std::max(64, 2 * ncand) * cols);
        cand.middleCols(ncand * cols, cols) = Wb.middleCols(b * cols, cols);
        cand_cost.push_back(J);
        ++ncand;
      }
    }
    if (!out.feasible || ncand == 0) return;
    std::vector<int> order(static_cast<std::size_t>(ncand));
    for (int q = 0; q < ncand; ++q) order[static_cast<std::size_t>(q)] = q;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return cand_cost[static_cast<std::size_t>(a)] < cand_cost[static_cast<std::size_t>(b)];
    });
    for (int q : order)
      if (check(cand, q * cols)) {
        out.cost = cand_cost[static_cast<std::size_t>(q)];
        break;
      }
  });

  SamplingOutcome best;
  for (auto& o : outcome) {
    best.improving += o.improving;
    if (o.feasible && o.cost < best.cost) {
      best.cost = o.cost;
      best.best = o.best;
      best.feasible = true;
    }
  }
  if (!best.feasible) {  // fall back to the sampling centres themselves
    std::vector<Eigen::MatrixXd> W(n, Eigen::MatrixXd::Zero(nw, 3));
    for (int i = 1; i < n; ++i)
      for (int k = 0; k < nw; ++k) {
        Vec3 d = centre[i][k] - joint_load[k];
        W[i].row(k) = (Tz / std::max(d.z(), 0.2 * l)) * d.transpose();
      }
    best.best = build(W);
    best.cost = history_cost(best.best, st.cost_order);
  }
  return best;
}

// Mean direction of T over [t0, t1] (seed (3.30) style).
// Max-min direction: the unit n maximising min(min_j n . p_j, min_j -n . q_j), by a pattern
// search on the sphere started at n0 (the objective is concave on the hemisphere where it is
// positive, so the search converges to the optimum there). Used to linearize the lower tension
// bound (p = the initialization's control points of one vehicle in one segment) and the relative
// sectors (p, q = the normalized control points of the two vehicles): the linearization then
// keeps the initialization feasible whenever one plane can.
double min_margin(const Vec3& n, const std::vector<Vec3>& p, const std::vector<Vec3>& q) {
  double m = kInf;
  for (const auto& v : p) m = std::min(m, n.dot(v));
  for (const auto& v : q) m = std::min(m, -n.dot(v));
  return m;
}
Vec3 max_min_direction(Vec3 n, const std::vector<Vec3>& p, const std::vector<Vec3>& q) {
  n.normalize();
  double f = min_margin(n, p, q);
  for (double step = 0.2; step > 2e-4; step *= 0.5) {
    for (bool improved = true; improved;) {
      improved = false;
      const Vec3 e1 = (std::abs(n.z()) < 0.9 ? n.cross(Vec3::UnitZ()) : n.cross(Vec3::UnitX())).normalized();
      const Vec3 e2 = n.cross(e1);
      for (int d = 0; d < 8; ++d) {
        const double a = 2.0 * M_PI * d / 8;
        const Vec3 c = (n + step * (std::cos(a) * e1 + std::sin(a) * e2)).normalized();
        const double fc = min_margin(c, p, q);
        if (fc > f + 1e-12) {
          f = fc;
          n = c;
          improved = true;
          break;
        }
      }
    }
  }
  return n;
}

// Control points of T_a - T_b on segment k at the common degree (the lower one elevated).
std::vector<Vec3> difference_control_points(const PiecewiseBernstein& A, const PiecewiseBernstein& B, int k) {
  Eigen::MatrixXd ca = A.segment_control_points(k), cb = B.segment_control_points(k);
  const int da = static_cast<int>(ca.rows()) - 1, db = static_cast<int>(cb.rows()) - 1;
  if (da < db) ca = bernstein::elevation_matrix(da, db - da) * ca;
  if (db < da) cb = bernstein::elevation_matrix(db, da - db) * cb;
  std::vector<Vec3> out;
  for (int j = 0; j < ca.rows(); ++j) out.emplace_back((ca.row(j) - cb.row(j)).transpose());
  return out;
}

Vec3 mean_direction(const PiecewiseBernstein& T, double t0, double t1) {
  Vec3 m = Vec3::Zero();
  const int s = 10;
  for (int i = 0; i <= s; ++i) m += T.evaluate3(t0 + (t1 - t0) * i / s).normalized();
  return m.normalized();
}


// Equality rows scaled to unit infinity norm (the derivative rows of the continuity and boundary
// conditions carry factors up to d!/(d-3)! = 210, which hurts the conditioning of Problem 3).
Eigen::VectorXd row_scale(const SpMat& A) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(A.rows());
  for (int c = 0; c < A.outerSize(); ++c)
    for (SpMat::InnerIterator it(A, c); it; ++it) m(it.row()) = std::max(m(it.row()), std::abs(it.value()));
  for (int r = 0; r < m.size(); ++r) m(r) = m(r) > 0 ? 1.0 / m(r) : 1.0;
  return m;
}
SpMat normalized_rows(const SpMat& A, const Eigen::VectorXd&) { return row_scale(A).asDiagonal() * A; }
Eigen::VectorXd normalized_rhs(const SpMat& A, const Eigen::VectorXd& b) { return row_scale(A).cwiseProduct(b); }

}  // namespace

const char* to_string(TensionStage s) {
  switch (s) {
    case TensionStage::None: return "none";
    case TensionStage::Sampling: return "tension_sampling";
    case TensionStage::Sectors: return "tension_sectors";
    case TensionStage::Socp: return "tension_socp";
  }
  return "unknown";
}

bool SafeFlightSector::contains(const Vec3& d, double tol) const {
  for (const auto& h : normals)
    if (h.dot(d) < -tol) return false;
  return true;
}

bool SafeFlightSector::convex() const {
  const int n = static_cast<int>(vertices.size());
  for (int g = 0; g < n; ++g) {
    const Vec3& p = vertices[(g + n - 1) % n];
    const Vec3& c = vertices[g];
    const Vec3& x = vertices[(g + 1) % n];
    if (c.dot(p.cross(x)) > 1e-12) return false;  // c inside the plane of its neighbours: reflex
  }
  return true;
}

std::vector<Vec3> SafeFlightSector::window(double azimuth, double half_width) const {
  const int nv = static_cast<int>(alpha.size());
  if (nv == 0 || star_normals.size() != alpha.size()) return normals;  // not built: the convex sector
  const double da = 2 * M_PI / nv;
  const double w = std::clamp(half_width, 0.0, M_PI / 2);
  int lo = static_cast<int>(std::floor((azimuth - w) / da));
  int hi = static_cast<int>(std::ceil((azimuth + w) / da));
  if (hi == lo) ++hi;
  while ((hi - lo) * da > M_PI - 1e-6 && hi - lo > 1) {  // keep the wedge union convex
    const double cut_lo = azimuth - lo * da, cut_hi = hi * da - azimuth;
    if (cut_lo > cut_hi) ++lo; else --hi;
  }
  std::vector<Vec3> out;
  for (int g = lo; g < hi; ++g) out.push_back(star_normals[((g % nv) + nv) % nv]);
  const double a0 = lo * da, a1 = hi * da;
  out.emplace_back(-std::sin(a0), std::cos(a0), 0.0);  // counter-clockwise of a0
  out.emplace_back(std::sin(a1), -std::cos(a1), 0.0);  // clockwise of a1
  return out;
}

bool SafeFlightSector::star_contains(const Vec3& d, double margin) const {
  if (star_normals.size() != alpha.size() || alpha.empty()) return contains(d, -margin);  // not built
  const int g = wedge_of(std::atan2(d.y(), d.x()), static_cast<int>(alpha.size()));
  return star_normals[g].dot(d.normalized()) >= margin;
}

std::vector<Vec3> formation_tensions(int n, double mL, double g, double elevation, double heading) {
  std::vector<Vec3> T;
  const double mag = mL * g / (n * std::sin(elevation));
  for (int i = 0; i < n; ++i) T.push_back(mag * unit_dir(heading + 2.0 * M_PI * i / n, elevation));
  return T;
}

double formation_elevation(const TeamBounds& b, double mL, double g) {
  const double mid = 0.5 * (b.tension_min + b.tension_max);
  const double s = std::clamp(mL * g / (b.vehicles * mid), 0.0, 1.0);
  return std::clamp(std::asin(s), b.beta_min, b.beta_max);
}

Eigen::MatrixXd first_tension_control_points(const Eigen::MatrixXd& load_cp, const Eigen::MatrixXd& sum_cp,
                                             double mL, double g, double T) {
  const int dL = static_cast<int>(load_cp.rows()) - 1;
  const int dT = static_cast<int>(sum_cp.rows()) - 1;
  const int d1 = first_degree(dL, dT);
  Eigen::MatrixXd acc = bernstein::derivative_matrix(dL, 2, T) * load_cp;  // (3.18)
  if (d1 > dL - 2) acc = bernstein::elevation_matrix(dL - 2, d1 - (dL - 2)) * acc;
  Eigen::MatrixXd c1 = mL * acc - bernstein::elevation_matrix(dT, d1 - dT) * sum_cp;  // (3.21)
  c1.col(2).array() += mL * g;  // partition of unity: a constant adds to every control point
  return c1;
}

std::vector<Vec3> obstacle_surface_points(const std::vector<Obstacle>& obstacles, double h, double z_lo, double z_hi,
                                          const Eigen::Vector2d& xy_lo, const Eigen::Vector2d& xy_hi) {
  std::vector<Vec3> pts;
  auto budget = [&](std::size_t i, double count) {  // before sampling obstacle i
    if (static_cast<double>(pts.size()) + count > static_cast<double>(kMaxSurfacePoints))
      throw InvalidInput(fmt::format("obstacles[{}]", i),
                         fmt::format("its part near the load path needs {:.3g} surface points at the team planner's "
                                     "spacing of {} m for the safe flight sectors (at most {} for all obstacles); "
                                     "split or shrink it",
                                     count, h, kMaxSurfacePoints));
  };
  auto cells = [&](double extent) { return std::max(1.0, std::ceil(extent / h)); };
  for (std::size_t oi = 0; oi < obstacles.size(); ++oi) {
    const Obstacle& ob = obstacles[oi];
    switch (ob.shape) {
      case Obstacle::Shape::Box: {
        const Vec3 lo = ob.min.cwiseMax(Vec3(xy_lo.x(), xy_lo.y(), z_lo));
        const Vec3 hi = ob.max.cwiseMin(Vec3(xy_hi.x(), xy_hi.y(), z_hi));
        if ((hi.array() < lo.array()).any()) break;
        double count = 0.0;
        for (int ax = 0; ax < 3; ++ax)
          count += 2.0 * (cells(hi[(ax + 1) % 3] - lo[(ax + 1) % 3]) + 1) * (cells(hi[(ax + 2) % 3] - lo[(ax + 2) % 3]) + 1);
        budget(oi, count);
        for (int ax = 0; ax < 3; ++ax) {
          const int u = (ax + 1) % 3, v = (ax + 2) % 3;
          const int nu = static_cast<int>(cells(hi[u] - lo[u]));
          const int nv = static_cast<int>(cells(hi[v] - lo[v]));
          for (int side = 0; side < 2; ++side)
            for (int a = 0; a <= nu; ++a)
              for (int b = 0; b <= nv; ++b) {
                Vec3 p;
                p[ax] = side ? hi[ax] : lo[ax];
                p[u] = lo[u] + (hi[u] - lo[u]) * a / nu;
                p[v] = lo[v] + (hi[v] - lo[v]) * b / nv;
                pts.push_back(p);
              }
        }
        break;
      }
      case Obstacle::Shape::Cylinder: {
        const double zl = std::max(ob.z_min, z_lo), zh = std::min(ob.z_max, z_hi);
        if (zh < zl) break;
        const Eigen::Vector2d c = ob.center.head<2>();
        if ((c.array() + ob.radius < xy_lo.array()).any() || (c.array() - ob.radius > xy_hi.array()).any()) break;
        const double na_d = std::max(8.0, std::ceil(2 * M_PI * ob.radius / h));
        const double nr_d = cells(ob.radius);
        budget(oi, na_d * (cells(zh - zl) + 1) + 2.0 * (nr_d + 1) * na_d);
        const int na = static_cast<int>(na_d);
        const int nz = static_cast<int>(cells(zh - zl));
        for (int a = 0; a < na; ++a)
          for (int b = 0; b <= nz; ++b) {
            const double th = 2 * M_PI * a / na;
            pts.emplace_back(ob.center.x() + ob.radius * std::cos(th), ob.center.y() + ob.radius * std::sin(th),
                             zl + (zh - zl) * b / nz);
          }
        // caps (when inside the range)
        for (double zc : {ob.z_min, ob.z_max}) {
          if (zc < z_lo || zc > z_hi) continue;
          const int nr = static_cast<int>(nr_d);
          for (int r = 0; r <= nr; ++r) {
            const double rad = ob.radius * r / nr;
            const int nn = std::max(1, static_cast<int>(std::ceil(2 * M_PI * rad / h)));
            for (int a = 0; a < nn; ++a)
              pts.emplace_back(ob.center.x() + rad * std::cos(2 * M_PI * a / nn),
                               ob.center.y() + rad * std::sin(2 * M_PI * a / nn), zc);
          }
        }
        break;
      }
      case Obstacle::Shape::Ellipsoid: {
        const double amax = ob.semi_axes.maxCoeff();
        const double ah = std::max(ob.semi_axes.x(), ob.semi_axes.y());  // widest horizontal radius
        const Eigen::Vector2d c = ob.center.head<2>();
        if ((c.array() + ah < xy_lo.array()).any() || (c.array() - ah > xy_hi.array()).any()) break;
        // only the latitudes whose points lie in the slab: z = c_z + a_z sin(ph)
        const double az = ob.semi_axes.z();
        const double ph0 = std::asin(std::clamp((z_lo - ob.center.z()) / az, -1.0, 1.0));
        const double ph1 = std::asin(std::clamp((z_hi - ob.center.z()) / az, -1.0, 1.0));
        if (ph1 < ph0 || z_hi < ob.center.z() - az || z_lo > ob.center.z() + az) break;
        const double nlat_d = std::max(6.0, std::ceil(amax * (ph1 - ph0) / h));
        budget(oi, (nlat_d + 1) * std::max(1.0, std::ceil(2 * M_PI * ah / h)));
        const int nlat = static_cast<int>(nlat_d);
        const Mat3 Rz = Eigen::AngleAxisd(ob.yaw, Vec3::UnitZ()).toRotationMatrix();
        for (int i = 0; i <= nlat; ++i) {
          const double ph = ph0 + (ph1 - ph0) * i / nlat;
          const int nlon = std::max(1, static_cast<int>(std::ceil(2 * M_PI * ah * std::cos(ph) / h)));
          for (int j = 0; j < nlon; ++j) {
            const double th = 2 * M_PI * j / nlon;
            const Vec3 u(std::cos(ph) * std::cos(th), std::cos(ph) * std::sin(th), std::sin(ph));
            const Vec3 p = ob.center + Rz * ob.semi_axes.cwiseProduct(u);
            if (p.z() >= z_lo && p.z() <= z_hi) pts.push_back(p);
          }
        }
        break;
      }
    }
  }
  return pts;
}

SectorObstacles relative_obstacles(const std::vector<Vec3>& points, const PiecewiseBernstein& load, double t0,
                                   double t1, const TensionInput& in, const TensionSettings& st, std::size_t first_ball,
                                   double ball_radius) {
  SectorObstacles out;
  const double l = in.cable_length;
  const int steps = std::max(1, static_cast<int>(std::ceil((t1 - t0) / st.sector_time_step)));
  std::vector<Vec3> xs;
  double max_step = 0.0;
  for (int s = 0; s <= steps; ++s) {
    xs.push_back(load.evaluate3(t0 + (t1 - t0) * s / steps));
    if (s > 0) max_step = std::max(max_step, (xs[s] - xs[s - 1]).norm());
  }
  // Discretisation slack: half the surface spacing and half the load displacement between samples.
  const double slack = 0.5 * st.point_spacing * std::sqrt(2.0) + 0.5 * max_step;
  const double rv0 = in.vehicle_radius + st.clearance_margin + slack;
  const double rc0 = in.cable_radius + st.clearance_margin + slack;
  const double ball = std::max(0.0, ball_radius);
  const double inner2 = in.load_radius * in.load_radius;  // points inside the load are skipped
  Vec3 lo = xs[0], hi = xs[0];
  for (const auto& x : xs) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  lo.array() -= l + rv0 + ball;
  hi.array() += l + rv0 + ball;
  // One direction per cell of side point_spacing of the relative position (the first one met),
  // for points and balls apart: a bitmap over the cube of half-width reach around the load.
  const double q = st.point_spacing;
  const double R = l + rv0 + ball;
  const int c0 = static_cast<int>(std::floor(-R / q)) - 1;
  const int nc = static_cast<int>(std::floor(R / q)) + 2 - c0;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(nc) * nc * nc, 0);
  auto first_in_cell = [&](const Vec3& r, bool is_ball) {
    const int i = std::clamp(static_cast<int>(std::floor(r.x() / q)) - c0, 0, nc - 1);
    const int j = std::clamp(static_cast<int>(std::floor(r.y() / q)) - c0, 0, nc - 1);
    const int k = std::clamp(static_cast<int>(std::floor(r.z() / q)) - c0, 0, nc - 1);
    std::uint8_t& cell = seen[(static_cast<std::size_t>(k) * nc + j) * nc + i];
    const std::uint8_t bit = is_ball ? 2 : 1;  // a ball is not shadowed by a point of its cell
    if (cell & bit) return false;
    cell |= bit;
    return true;
  };
  for (std::size_t ip = 0; ip < points.size(); ++ip) {
    const Vec3& p = points[ip];
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
    // A ball keeps its radius more from the vehicle sphere and the cable than a point.
    const double grow = ip >= first_ball ? ball : 0.0;
    const double rv = rv0 + grow, rc = rc0 + grow, reach = l + rv;
    const double reach2 = reach * reach;
    for (const auto& x : xs) {
      const Vec3 r = p - x;
      const double rho2 = r.squaredNorm();
      if (rho2 > reach2 || rho2 < inner2) continue;  // out of reach, or inside the load
      const double rho = std::sqrt(rho2);
      if (!first_in_cell(r, grow > 0.0)) continue;
      // Angular radius phi*: vehicle sphere |p - l u| < rv, or cable segment within rc.
      double phi = 0.0;
      if (std::abs(rho - l) < rv) {
        const double c = (rho * rho + l * l - rv * rv) / (2 * rho * l);
        phi = std::acos(std::clamp(c, -1.0, 1.0));
      }
      if (rho <= l + rc) phi = std::max(phi, std::asin(std::min(1.0, rc / rho)));

      out.direction.push_back(r / rho);
      out.angle.push_back(std::min(phi, M_PI / 2));
    }
  }
  return out;
}

namespace {

struct SectorWork {
  int nv = 8;
  std::vector<double> sin_angle, cos_angle;       // sin, cos(phi*) per obstacle direction (computed once)
  std::vector<Vec3> a_normal, b_normal;           // inward normals of the vertical planes at alpha_g, alpha_g+1
  std::vector<std::vector<int>> wedge_points;     // candidate points per wedge
};

void update_vertices(SafeFlightSector& s) {
  const int n = static_cast<int>(s.alpha.size());
  s.vertices.resize(n);
  s.normals.resize(n);
  for (int g = 0; g < n; ++g) s.vertices[g] = unit_dir(s.alpha[g], s.beta[g]);
  for (int g = 0; g < n; ++g) s.normals[g] = s.vertices[g].cross(s.vertices[(g + 1) % n]).normalized();
}

// Whether unit p is within angle phi (in [0, pi/2], given as sin and cos) of the 2D cone
// {lambda u + mu w : lambda, mu >= 0} (u, w unit). The angle is asin |p . n| when p projects
// into the cone (n its plane's normal), else the smaller one to u and w; compared through sines
// and cosines (asin and acos are monotone), no trigonometry.
bool face_within(const Vec3& p, const Vec3& u, const Vec3& w, double sin_phi, double cos_phi) {
  const Vec3 nrm = u.cross(w);
  const double nn = nrm.norm();
  if (nn > 1e-12) {
    const Vec3 n = nrm / nn;
    const Vec3 q = p - p.dot(n) * n;  // projection on the plane of u, w
    // q = lambda u + mu w  <=>  lambda = (q x w).n / nn, mu = (u x q).n / nn
    const double lambda = q.cross(w).dot(n), mu = u.cross(q).dot(n);
    if (lambda >= 0 && mu >= 0 && q.squaredNorm() > 1e-24) return std::min(1.0, std::abs(p.dot(n))) <= sin_phi;
  }
  return std::max(std::clamp(p.dot(u), -1.0, 1.0), std::clamp(p.dot(w), -1.0, 1.0)) >= cos_phi;
}

// Whether p is within angle phi of the wedge cone(e3, nu_g, nu_g+1) (always, inside it).
bool wedge_within(const Vec3& p, const Vec3& v0, const Vec3& v1, const Vec3& a, const Vec3& b, const Vec3& h,
                  double sin_phi, double cos_phi) {
  if (p.dot(a) >= 0 && p.dot(b) >= 0 && p.dot(h) >= 0) return true;
  const Vec3 e3 = Vec3::UnitZ();
  return face_within(p, e3, v0, sin_phi, cos_phi) || face_within(p, e3, v1, sin_phi, cos_phi) ||
         face_within(p, v0, v1, sin_phi, cos_phi);
}

bool wedge_free(const SafeFlightSector& s, const SectorObstacles& ob, const SectorWork& w, int g) {
  const int n = static_cast<int>(s.alpha.size());
  const Vec3& v0 = s.vertices[g];
  const Vec3& v1 = s.vertices[(g + 1) % n];
  const Vec3 h = v0.cross(v1).normalized();
  for (int p : w.wedge_points[g]) {
    const Vec3& d = ob.direction[p];
    if (d.dot(h) < -w.sin_angle[p]) continue;  // separated by the face plane
    if (wedge_within(d, v0, v1, w.a_normal[g], w.b_normal[g], h, w.sin_angle[p], w.cos_angle[p])) return false;
  }
  return true;
}

// beta_min > -pi/2: the sector never reaches below the elevation beta_min (its vertices stay at
// or above it, and with at least three of them no face spans more than 180 degrees of azimuth,
// so a face's arc lies above its lower end), so a cap whose top is below beta_min is left out.
SectorWork make_work(const SafeFlightSector& s, const SectorObstacles& ob, double beta_min = -M_PI / 2) {
  SectorWork w;
  const int n = static_cast<int>(s.alpha.size());
  w.nv = n;
  w.wedge_points.assign(n, {});
  for (int g = 0; g < n; ++g) {
    const double a0 = s.alpha[g], a1 = s.alpha[(g + 1) % n];
    w.a_normal.emplace_back(-std::sin(a0), std::cos(a0), 0.0);  // inside: counter-clockwise of a0
    w.b_normal.emplace_back(std::sin(a1), -std::cos(a1), 0.0);  // inside: clockwise of a1
  }
  const bool floor = n >= 3 && beta_min > -M_PI / 2;
  for (int p = 0; p < static_cast<int>(ob.direction.size()); ++p) {
    const double sp = std::sin(ob.angle[p]);
    w.sin_angle.push_back(sp);
    w.cos_angle.push_back(std::cos(ob.angle[p]));
    if (floor && std::asin(std::clamp(ob.direction[p].z(), -1.0, 1.0)) + ob.angle[p] < beta_min - 1e-9) continue;
    for (int g = 0; g < n; ++g)  // superset of the wedges the point can reach
      if (ob.direction[p].dot(w.a_normal[g]) >= -sp && ob.direction[p].dot(w.b_normal[g]) >= -sp)
        w.wedge_points[g].push_back(p);
  }
  return w;
}

}  // namespace

bool sector_free(const SafeFlightSector& s, const SectorObstacles& ob) {
  const SectorWork w = make_work(s, ob);
  for (int g = 0; g < w.nv; ++g)
    if (!wedge_free(s, ob, w, g)) return false;
  return true;
}

bool free_cone(const SectorObstacles& ob, const Vec3& around, int max_planes, std::vector<Vec3>& normals) {
  normals.clear();
  const Vec3 e = around.normalized();
  const std::size_t N = ob.direction.size();
  // gap = angle from e to the cap's edge; the nearest cap not yet excluded gets the next plane
  std::vector<double> gap(N), sin_phi(N);
  for (std::size_t j = 0; j < N; ++j) {
    gap[j] = std::acos(std::clamp(e.dot(ob.direction[j]), -1.0, 1.0)) - ob.angle[j];
    sin_phi[j] = std::sin(ob.angle[j]);
  }
  std::vector<char> done(N, 0);
  for (;;) {
    std::size_t best = N;
    for (std::size_t j = 0; j < N; ++j)
      if (!done[j] && (best == N || gap[j] < gap[best])) best = j;
    if (best == N) return true;
    if (static_cast<int>(normals.size()) >= max_planes) return false;
    // h at 90 deg + phi from d, in the plane of d and e on e's side: h . q >= 0 keeps q at
    // least phi from d (angle(q, d) >= angle(h, d) - angle(q, h) >= phi)
    const Vec3& d = ob.direction[best];
    Vec3 p = e - e.dot(d) * d;
    if (p.norm() < 1e-9) p = Vec3::UnitZ() - d.z() * d;
    if (p.norm() < 1e-9) p = Vec3::UnitX() - d.x() * d;
    p.normalize();
    const Vec3 h = (std::cos(ob.angle[best]) * p - sin_phi[best] * d).normalized();
    normals.push_back(h);
    for (std::size_t j = 0; j < N; ++j)
      if (!done[j] && h.dot(ob.direction[j]) <= -sin_phi[j] + 1e-12) done[j] = 1;
    done[best] = 1;  // excluded by construction (rounding aside)
  }
}

void make_sector_convex(SafeFlightSector& s, double dbeta) {
  // Algorithm 6 with the OCR errors corrected (docs/team_tension.md): for a reflex vertex gamma,
  // raise the neighbour with the lower beta (beta_{gamma-1} or beta_{gamma+1}) by dbeta and
  // recompute that neighbour from its OWN azimuth. Repeat until no vertex is reflex.
  const int n = static_cast<int>(s.alpha.size());
  update_vertices(s);
  for (int guard = 0; guard < 100000; ++guard) {
    bool changed = false;
    for (int g = 0; g < n; ++g) {
      const int gp = (g + n - 1) % n, gn = (g + 1) % n;
      const Vec3 normal = s.vertices[gp].cross(s.vertices[gn]);
      if (s.vertices[g].dot(normal) <= 1e-12) continue;  // convex at gamma
      const int lower = s.beta[gp] < s.beta[gn] ? gp : gn;
      s.beta[lower] = std::min(s.beta[lower] + dbeta, M_PI / 2 - 1e-3);
      s.vertices[lower] = unit_dir(s.alpha[lower], s.beta[lower]);
      changed = true;
    }
    if (!changed) break;
  }
  update_vertices(s);
}

bool build_safe_flight_sector(const SectorObstacles& ob, int nv, double beta_min, double dbeta, SafeFlightSector& s) {
  s.alpha.resize(nv);
  s.beta.assign(nv, M_PI / 2 - 0.02);
  for (int g = 0; g < nv; ++g) s.alpha[g] = 2.0 * M_PI * g / nv;  // (3.23), full circle
  update_vertices(s);
  const SectorWork w = make_work(s, ob, beta_min);
  auto all_free = [&]() {
    for (int g = 0; g < nv; ++g)
      if (!wedge_free(s, ob, w, g)) return false;
    return true;
  };
  if (!all_free()) return false;
  // (a) the widest circular cone (uniform beta) without collision
  for (double b = std::max(s.beta[0] - dbeta, beta_min);; b = std::max(b - dbeta, beta_min)) {
    const auto saved = s.beta;
    std::fill(s.beta.begin(), s.beta.end(), b);
    update_vertices(s);
    if (!all_free()) {
      s.beta = saved;
      update_vertices(s);
      break;
    }
    if (b <= beta_min) break;
  }
  // (b) expand the vertices one by one while the two adjacent wedges stay free
  for (bool grew = true; grew;) {
    grew = false;
    for (int g = 0; g < nv; ++g) {
      if (s.beta[g] <= beta_min + 1e-12) continue;
      const double nb = std::max(s.beta[g] - dbeta, beta_min);
      const double old = s.beta[g];
      s.beta[g] = nb;
      s.vertices[g] = unit_dir(s.alpha[g], nb);
      if (wedge_free(s, ob, w, (g + nv - 1) % nv) && wedge_free(s, ob, w, g)) {
        grew = true;
      } else {
        s.beta[g] = old;
        s.vertices[g] = unit_dir(s.alpha[g], old);
      }
    }
  }
  // the star-shaped sector, for per-vehicle windows (SafeFlightSector::window)
  update_vertices(s);
  s.star_beta = s.beta;
  s.star_normals = s.normals;
  // (c) Algorithm 6: shrink until convex (a subset of a free star-shaped cone is free)
  make_sector_convex(s, dbeta);
  return true;
}

namespace {

// ---- Problem 3, stage by stage ------------------------------------------------------------------
// layout (SocpBase: variable indexing, equalities, cost) -> linearization around a reference
// history (Linearization) -> assembly (build_socp, optionally elastic) -> solve -> extraction.

// Everything of Problem 3 that does not depend on the linearization: the variable layout, the
// cost with its proximal regularization, the boundary/continuity rows and the load equation.
struct SocpBase {
  PiecewiseLayout lay, lay1;
  int n = 0, nB = 0, NT = 0, N1 = 0, d1 = 0, degree = 0, base1 = 0, nvar = 0;
  SpMat Hs;                               // cost Hessian of one axis
  double eps = 0.0;                       // proximal weight
  std::vector<Eigen::VectorXd> ceqs;      // equality optimum per (i >= 1, axis)
  std::vector<SpMat> bnd_A;               // normalized boundary + continuity rows per (i, axis)
  std::vector<Eigen::VectorXd> bnd_b;
  SpMat load_A;                           // (3.21): c_1 + E sum c_i = m_L D2 c_L + m_L g e3
  Eigen::VectorXd load_b;
  // Constraint points per segment as rows of weights over the segment's control points: T_1 on
  // the control points of its `first_tension_pieces` sub-intervals (its polygon carries the load's
  // acceleration polygon and is loose), the others on their own control points.
  Eigen::MatrixXd w_first, w_other;
  int var(int i, int a, int k, int j) const {
    return i == 0 ? base1 + a * N1 + lay1.index(k, j) : ((i - 1) * 3 + a) * NT + lay.index(k, j);
  }
  int ncp(int i) const { return i == 0 ? d1 + 1 : degree + 1; }
  const Eigen::MatrixXd& weights(int i) const { return i == 0 ? w_first : w_other; }
  // Constraint points of a plane-form relative sector: the whole segment's weights, or the
  // control points of its part [u0, u1].
  Eigen::MatrixXd relative_weights(int i, const RelativeSector& r) const {
    if (r.u0 == 0.0 && r.u1 == 1.0) return weights(i);
    return bernstein::subdivision_matrix(ncp(i) - 1, r.u0, r.u1);
  }
  std::vector<Vec3> piece_points(const PiecewiseBernstein& T, int i, int k, double u0, double u1) const {
    if (u0 == 0.0 && u1 == 1.0) return points(T, i, k, true);
    const Eigen::MatrixXd c = bernstein::subdivision_matrix(ncp(i) - 1, u0, u1) * T.segment_control_points(k);
    std::vector<Vec3> out;
    for (int j = 0; j < c.rows(); ++j) out.push_back(Vec3(c.row(j).transpose()).normalized());
    return out;
  }
  std::vector<Vec3> points(const PiecewiseBernstein& T, int i, int k, bool normalize) const {
    const Eigen::MatrixXd c = weights(i) * T.segment_control_points(k);
    std::vector<Vec3> out;
    for (int j = 0; j < c.rows(); ++j) {
      Vec3 v = c.row(j).transpose();
      out.push_back(normalize ? Vec3(v.normalized()) : v);
    }
    return out;
  }
};

SocpBase make_socp_base(const TensionInput& in, const TensionSettings& st, const PiecewiseLayout& lay,
                        const PiecewiseLayout& lay1) {
  SocpBase b;
  b.lay = lay;
  b.lay1 = lay1;
  b.n = in.vehicles;
  b.nB = lay.segments;
  b.NT = lay.coeffs_per_axis();
  b.N1 = lay1.coeffs_per_axis();
  b.d1 = lay1.degree;
  b.degree = lay.degree;
  b.base1 = (b.n - 1) * 3 * b.NT;
  b.nvar = b.base1 + 3 * b.N1;
  b.w_other = Eigen::MatrixXd::Identity(b.degree + 1, b.degree + 1);
  const int pieces = std::max(1, st.first_tension_pieces);
  b.w_first.resize(pieces * (b.d1 + 1), b.d1 + 1);
  for (int p = 0; p < pieces; ++p)
    b.w_first.middleRows(p * (b.d1 + 1), b.d1 + 1) =
        pieces == 1 ? Eigen::MatrixXd::Identity(b.d1 + 1, b.d1 + 1)
                    : bernstein::subdivision_matrix(b.d1, static_cast<double>(p) / pieces, static_cast<double>(p + 1) / pieces);
  const int nb = st.boundary_order + 1;
  // Conditioning (docs/team_tension.md): proximal term eps |c - c_eq|^2, c_eq the minimiser of
  // the cost under the equalities alone (a closed-form null-space solve).
  const Eigen::MatrixXd Hd = Eigen::MatrixXd(bernstein::cost_hessian(lay, st.cost_order));
  b.Hs = bernstein::cost_hessian(lay, st.cost_order);
  Eigen::MatrixXd Aeq;
  {
    const Eigen::VectorXd z = Eigen::VectorXd::Zero(nb);
    const auto all = bernstein::stack(bernstein::boundary_constraints(lay, z, z),
                                      bernstein::continuity_constraints(lay, st.continuity_order));
    Aeq = Eigen::MatrixXd(all.A);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Aeq, Eigen::ComputeFullU | Eigen::ComputeFullV);
  int rank = 0;
  for (int q = 0; q < svd.singularValues().size(); ++q)
    if (svd.singularValues()(q) > 1e-10 * svd.singularValues()(0)) ++rank;
  const Eigen::MatrixXd N0 = svd.matrixV().rightCols(b.NT - rank);
  const Eigen::MatrixXd M = N0.transpose() * Hd * N0;
  const Eigen::LDLT<Eigen::MatrixXd> Mf(0.5 * (M + M.transpose()));
  const auto cont = bernstein::continuity_constraints(lay, st.continuity_order);
  for (int i = 1; i < b.n; ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::VectorXd s0 = Eigen::VectorXd::Zero(nb), s1 = Eigen::VectorXd::Zero(nb);
      s0(0) = in.start_tension[i](a);
      s1(0) = in.goal_tension[i](a);
      const auto bc = bernstein::boundary_constraints(lay, s0, s1);
      Eigen::VectorXd bvals = Eigen::VectorXd::Zero(Aeq.rows());
      bvals.head(bc.b.size()) = bc.b;
      const Eigen::VectorXd cp = svd.solve(bvals);
      b.ceqs.emplace_back(cp - N0 * Mf.solve(N0.transpose() * (Hd * cp)));
      const auto all = bernstein::stack(bc, cont);
      b.bnd_A.push_back(normalized_rows(all.A, all.b));
      b.bnd_b.push_back(normalized_rhs(all.A, all.b));
    }
  b.eps = st.regularization * Hd.cwiseAbs().maxCoeff();
  const double Tseg = lay.segment_duration;
  const Eigen::MatrixXd E = bernstein::elevation_matrix(lay.degree, b.d1 - lay.degree);
  std::vector<Eigen::Triplet<double>> t;
  b.load_b.resize(3 * b.N1);
  int r = 0;
  for (int k = 0; k < b.nB; ++k) {
    const Eigen::MatrixXd c1const = first_tension_control_points(
        in.load.segment_control_points(k), Eigen::MatrixXd::Zero(lay.degree + 1, 3), in.load_mass, in.gravity, Tseg);
    for (int j = 0; j <= b.d1; ++j)
      for (int a = 0; a < 3; ++a, ++r) {
        t.emplace_back(r, b.var(0, a, k, j), 1.0);
        for (int i = 1; i < b.n; ++i)
          for (int m = 0; m <= lay.degree; ++m)
            if (E(j, m) != 0.0) t.emplace_back(r, b.var(i, a, k, m), E(j, m));
        b.load_b(r) = c1const(j, a);
      }
  }
  b.load_A.resize(3 * b.N1, b.nvar);
  b.load_A.setFromTriplets(t.begin(), t.end());
  return b;
}

// The linearized constraints of Problem 3 around a reference history (the initialization, or a
// previous pass): lower-bound directions per vehicle and segment, and the relative sectors.
struct Linearization {
  std::vector<std::vector<Vec3>> lower_dir;   // [vehicle][segment]
  std::vector<std::vector<std::vector<Vec3>>> sector_normals;  // [vehicle][segment] (per-vehicle sectors)
  std::vector<RelativeSector> relative;       // per segment and pair
  std::vector<std::array<char, 2>> use_cone;  // per relative sector and side: cone or linear form
  double separation_angle = 0.0;
  double sphere_radius = 0.0;                 // delta_RSFS (sphere form), else 0
};

// The star-shaped sector with every vertex at beta_min: its windows bound the free cones from
// below (an inner polyhedral approximation of elevation >= beta_min around a direction).
SafeFlightSector elevation_floor(int nv, double beta_min) {
  SafeFlightSector s;
  s.alpha.resize(nv);
  s.beta.assign(nv, beta_min);
  for (int g = 0; g < nv; ++g) s.alpha[g] = 2.0 * M_PI * g / nv;
  update_vertices(s);
  s.star_beta = s.beta;
  s.star_normals = s.normals;
  return s;
}

Linearization linearize(const TensionInput& in, const TensionSettings& st, const SocpBase& b,
                        const std::vector<SafeFlightSector>& sectors, const std::vector<SectorObstacles>& part_obstacles,
                        const std::vector<PiecewiseBernstein>& ref, bool max_margin, bool sphere_form) {
  Linearization lin;
  const int n = b.n, nB = b.nB;
  const double l = in.cable_length, Tseg = b.lay.segment_duration;
  const double sep = std::min(0.999 * 2 * l, in.min_separation + st.separation_margin);
  lin.separation_angle = 2.0 * std::asin(sep / (2.0 * l));
  const double sine = std::sin(0.5 * lin.separation_angle);
  std::vector<std::vector<Vec3>> mean_dir(n, std::vector<Vec3>(nB));
  lin.lower_dir = mean_dir;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < nB; ++k) {
      mean_dir[i][k] = mean_direction(ref[i], k * Tseg, (k + 1) * Tseg);
      lin.lower_dir[i][k] =
          max_margin ? max_min_direction(mean_dir[i][k], b.points(ref[i], i, k, false), {}) : mean_dir[i][k];
    }
  if (st.per_vehicle_sectors) {
    const double w = st.sector_window > 0.0 ? st.sector_window : std::min(M_PI / n + M_PI / 12, 0.5 * M_PI - 0.05);
    const int P = static_cast<int>(sectors.size()) / nB;
    lin.sector_normals.assign(n, std::vector<std::vector<Vec3>>(sectors.size()));
    const SafeFlightSector floor = elevation_floor(std::max(3, st.sector_vertices), in.bounds.beta_min);
    // every (vehicle, sector) on its own: both cores (the free cones are most of the time)
    parallel_for(n * static_cast<int>(sectors.size()), st.threads, [&](int iq) {
        const int i = iq / static_cast<int>(sectors.size()), q = iq % static_cast<int>(sectors.size());
        if (sectors[q].free_space) return;
        const int k = q / P;
        const double u0 = static_cast<double>(q % P) / P, u1 = static_cast<double>(q % P + 1) / P;
        const Vec3 md = P == 1 ? mean_dir[i][k] : mean_direction(ref[i], (k + u0) * Tseg, (k + u1) * Tseg);
        // the window of the star-shaped sector, or the shared convex sector where that keeps the
        // reference's control points deeper inside (a window of a star that is not convex
        // within the window can be the narrower of the two)
        auto win = sectors[q].window(std::atan2(md.y(), md.x()), w);
        const auto pts = b.piece_points(ref[i], i, k, u0, u1);
        auto margin = [&](const std::vector<Vec3>& hs) {
          double m = kInf;
          for (const auto& p : pts)
            for (const auto& h : hs) m = std::min(m, h.dot(p));
          return m;
        };
        lin.sector_normals[i][q] = margin(win) >= margin(sectors[q].normals) ? std::move(win) : sectors[q].normals;
        std::vector<Vec3> cone;
        if (st.free_cones && q < static_cast<int>(part_obstacles.size()) &&
            free_cone(part_obstacles[q], md, st.free_cone_max_planes, cone)) {
          const auto low = floor.window(std::atan2(md.y(), md.x()), w);
          cone.insert(cone.end(), low.begin(), low.end());
          if (margin(cone) > margin(lin.sector_normals[i][q])) lin.sector_normals[i][q] = std::move(cone);
        }
      });
  }
  // Seed form: |T_a - T_b| >= delta_RSFS excludes every pair closer than theta_sep when both
  // magnitudes are in [T_min', T_max'] (convex in the magnitudes: largest at a corner).
  const double Tlo = in.bounds.tension_min * (1.0 + st.tension_margin);
  const double Thi = in.bounds.tension_max * (1.0 - st.tension_margin);
  const double cth = std::cos(lin.separation_angle);
  const double delta = std::sqrt(std::max(2.0 * Thi * Thi * (1.0 - cth), Thi * Thi + Tlo * Tlo - 2.0 * Thi * Tlo * cth));
  lin.sphere_radius = sphere_form ? delta : 0.0;
  const int pieces = sphere_form ? 1 : std::max(1, st.relative_pieces);
  for (int k = 0; k < nB; ++k)
    for (int p = 0; p < pieces; ++p) {
      const double u0 = static_cast<double>(p) / pieces, u1 = static_cast<double>(p + 1) / pieces;
      std::vector<Vec3> dir(n);
      for (int i = 0; i < n; ++i)
        dir[i] = pieces == 1 ? mean_dir[i][k] : mean_direction(ref[i], (k + u0) * Tseg, (k + u1) * Tseg);
    for (int a = 0; a < n; ++a)
      for (int c = a + 1; c < n; ++c) {
        RelativeSector r;
        r.segment = k;
        r.a = a;
        r.b = c;
        r.u0 = u0;
        r.u1 = u1;
        Vec3 d = dir[a] - dir[c];
        if (d.norm() < 1e-9) d = Vec3::UnitX();
        r.normal = d.normalized();  // project-and-linearize, (3.30)
        if (max_margin)
          r.normal = max_min_direction(r.normal, b.piece_points(ref[a], a, k, u0, u1), b.piece_points(ref[c], c, k, u0, u1));
        r.sine = sine;
        if (sphere_form) {  // (3.27)-(3.31): h . (T_a - T_b) >= delta_RSFS on the control points
          r.sphere = true;
          r.delta = delta;
          Vec3 m = Vec3::Zero();
          for (int q = 0; q <= 10; ++q)
            m += ref[a].evaluate3((k + q / 10.0) * Tseg) - ref[c].evaluate3((k + q / 10.0) * Tseg);
          if (m.norm() < 1e-9) m = r.normal;
          r.normal = m.normalized();
          if (max_margin) r.normal = max_min_direction(r.normal, difference_control_points(ref[a], ref[c], k), {});
        }
        lin.relative.push_back(r);
      }
    }
  // Relative planes: the cone s |T| <= n . T, or the linear sufficient form n . T >= s T_max
  // where the reference keeps n . T a factor 1/linear_separation_slack above s T_max.
  lin.use_cone.assign(lin.relative.size(), {1, 1});
  for (std::size_t q = 0; q < lin.relative.size(); ++q) {
    const auto& r = lin.relative[q];
    if (r.sphere) {
      lin.use_cone[q] = {0, 0};
      continue;
    }
    for (int side = 0; side < 2; ++side) {
      const int i = side == 0 ? r.a : r.b;
      const Vec3 g = side == 0 ? r.normal : Vec3(-r.normal);
      const Eigen::MatrixXd ci = b.relative_weights(i, r) * ref[i].segment_control_points(r.segment);
      double m = kInf;
      for (int j = 0; j < ci.rows(); ++j) m = std::min(m, g.dot(ci.row(j).transpose()));
      lin.use_cone[q][side] = st.separation_cones || r.sine * Thi > st.linear_separation_slack * m;
    }
  }
  return lin;
}

// Constraint families of Problem 3, for the elastic diagnosis.
enum class Family { LowerBound, UpperBound, Sector, RelativePlane, RelativeSphere };
const char* family_name(Family f) {
  switch (f) {
    case Family::LowerBound: return "tension lower bound";
    case Family::UpperBound: return "tension upper bound";
    case Family::Sector: return "safe flight sector";
    case Family::RelativePlane: return "relative safe flight sector";
    case Family::RelativeSphere: return "relative safe flight sector (sphere)";
  }
  return "?";
}
struct Group {
  Family family;
  int segment, a, b;  // b = -1 for single-vehicle families
};

struct Socp {
  ConvexProblem prob;
  std::vector<Group> groups;  // elastic: one slack variable per group, at slack0 + index
  int slack0 = -1;
  explicit Socp(int nvar) : prob(nvar) {}
};

// True when every part of segment k is free space (no sector constraints there).
bool segment_free(const std::vector<SafeFlightSector>& sectors, int nB, int k) {
  const int P = static_cast<int>(sectors.size()) / nB;
  for (int p = 0; p < P; ++p)
    if (!sectors[k * P + p].free_space) return false;
  return true;
}

// Rows of Problem 3 that a solve may leave out (solve_problem3): per sector plane
// (for_each_sector_row order), per constraint point of the tension bounds (for_each_point order)
// and per relative-sector row (for_each_relative_row order); empty = every row.
struct LazyMask {
  std::vector<char> sector, lower, upper, relative;
  static bool kept(const std::vector<char>& v, int q) { return v.empty() || v[static_cast<std::size_t>(q)]; }
};

// Every constraint point of the tension bounds in assembly order: f(q, i, k, j) for row j of
// b.weights(i) on vehicle i's control points in segment k.
template <class F>
void for_each_point(const SocpBase& b, F&& f) {
  int q = 0;
  for (int k = 0; k < b.nB; ++k)
    for (int i = 0; i < b.n; ++i)
      for (int j = 0; j < b.weights(i).rows(); ++j) f(q++, i, k, j);
}

// Every relative-sector row of Problem 3: f(row, q, side, j, W) for lin.relative[q]; the sphere
// form (side -1) has one row per control point j at the pair's common degree (W unused), the
// plane form one per row j of W = relative_weights on each side (linear or cone, lin.use_cone).
template <class F>
void for_each_relative_row(const SocpBase& b, const Linearization& lin, F&& f) {
  int row = 0;
  const Eigen::MatrixXd none;
  for (std::size_t q = 0; q < lin.relative.size(); ++q) {
    const auto& r = lin.relative[q];
    if (r.sphere) {
      const int d = std::max(b.ncp(r.a), b.ncp(r.b)) - 1;
      for (int j = 0; j <= d; ++j) f(row++, q, -1, j, none);
      continue;
    }
    for (int side = 0; side < 2; ++side) {
      const Eigen::MatrixXd W = b.relative_weights(side == 0 ? r.a : r.b, r);
      for (int j = 0; j < W.rows(); ++j) f(row++, q, side, j, W);
    }
  }
}

// The margin of a relative-sector row (>= 0 when it holds) and the size of the tensions it
// compares, at control points cp(i, k, m) (a Vec3).
template <class CP>
std::pair<double, double> relative_row_margin(const SocpBase& b, const Linearization& lin, double Tmax, std::size_t q,
                                              int side, int j, const Eigen::MatrixXd& W, CP&& cp) {
  const auto& r = lin.relative[q];
  if (side < 0) {
    const int da = b.ncp(r.a) - 1, db = b.ncp(r.b) - 1, d = std::max(da, db);
    const Eigen::MatrixXd Ea = bernstein::elevation_matrix(da, d - da), Eb = bernstein::elevation_matrix(db, d - db);
    Vec3 pa = Vec3::Zero(), pb = Vec3::Zero();
    for (int m = 0; m <= da; ++m) pa += Ea(j, m) * cp(r.a, r.segment, m);
    for (int m = 0; m <= db; ++m) pb += Eb(j, m) * cp(r.b, r.segment, m);
    return {r.normal.dot(pa - pb) - r.delta, std::max(pa.norm(), pb.norm())};
  }
  const int i = side == 0 ? r.a : r.b;
  const Vec3 g = side == 0 ? r.normal : Vec3(-r.normal);
  Vec3 p = Vec3::Zero();
  for (int m = 0; m < W.cols(); ++m)
    if (W(j, m) != 0.0) p += W(j, m) * cp(i, r.segment, m);
  return {g.dot(p) - r.sine * (lin.use_cone[q][side] ? p.norm() : Tmax), p.norm()};
}

// Every sector plane of Problem 3 in assembly order: f(row, W, i, k, j, h) for the plane
// h . (W.row(j) c_{i,k}) >= 0 on the control points c of vehicle i in segment k (row: the plane's
// index among all sector planes; build_socp, the lazy rows and their checks share this order).
template <class F>
void for_each_sector_row(const SocpBase& b, const std::vector<SafeFlightSector>& sectors, const Linearization& lin,
                         F&& f) {
  const int P = static_cast<int>(sectors.size()) / b.nB;
  int row = 0;
  for (int q = 0; q < static_cast<int>(sectors.size()); ++q) {
    if (sectors[q].free_space) continue;
    const int k = q / P;
    for (int i = 0; i < b.n; ++i) {
      const Eigen::MatrixXd W = P == 1 ? b.weights(i)
                                       : Eigen::MatrixXd(bernstein::subdivision_matrix(b.ncp(i) - 1, static_cast<double>(q % P) / P,
                                                                                       static_cast<double>(q % P + 1) / P));
      const std::vector<Vec3>& normals = lin.sector_normals.empty() ? sectors[q].normals : lin.sector_normals[i][q];
      for (int j = 0; j < W.rows(); ++j)
        for (const Vec3& h : normals) f(row++, W, i, k, j, h);
    }
  }
}

// Assembles Problem 3 for a linearization. Elastic: every inequality of a group (family, segment,
// vehicle or pair) is relaxed by that group's slack s_g >= 0, and the objective becomes
// cost / cost_scale + slack_weight sum_g s_g (always feasible; where the slacks are positive is
// what blocks the real problem).
Socp build_socp(const TensionInput& in, const TensionSettings& st, const SocpBase& b,
                const std::vector<SafeFlightSector>& sectors, const Linearization& lin, bool elastic,
                double cost_scale, const LazyMask* lazy = nullptr) {
  const int n = b.n, nB = b.nB;
  std::vector<Group> groups;
  auto group_index = [&](Family f, int k, int a, int c) {  // each group is created exactly once
    groups.push_back({f, k, a, c});
    return static_cast<int>(groups.size()) - 1;
  };
  // Group indices first (so that the variable count is known before building).
  std::vector<int> g_lower(static_cast<std::size_t>(n * nB)), g_upper(g_lower.size()), g_sector(g_lower.size());
  std::vector<int> g_rel(lin.relative.size());
  if (elastic) {
    for (int k = 0; k < nB; ++k)
      for (int i = 0; i < n; ++i) {
        g_lower[k * n + i] = group_index(Family::LowerBound, k, i, -1);
        g_upper[k * n + i] = group_index(Family::UpperBound, k, i, -1);
        g_sector[k * n + i] = segment_free(sectors, nB, k) ? -1 : group_index(Family::Sector, k, i, -1);
      }
    for (std::size_t q = 0; q < lin.relative.size(); ++q) {
      const auto& r = lin.relative[q];
      g_rel[q] = group_index(r.sphere ? Family::RelativeSphere : Family::RelativePlane, r.segment, r.a, r.b);
    }
  }
  const int nslack = elastic ? static_cast<int>(groups.size()) : 0;
  Socp out(b.nvar + nslack);
  out.groups = std::move(groups);
  out.slack0 = elastic ? b.nvar : -1;
  ConvexProblem& prob = out.prob;
  const double sigma = elastic ? 1.0 / cost_scale : 1.0;
  int idx = 0;
  for (int i = 1; i < n; ++i)
    for (int a = 0; a < 3; ++a, ++idx) {
      const int off = b.var(i, a, 0, 0);
      prob.add_hessian(b.Hs, off, sigma);
      for (int q = 0; q < b.NT; ++q) {
        prob.add_hessian_entry(off + q, off + q, sigma * b.eps);
        prob.add_linear(off + q, -sigma * b.eps * b.ceqs[idx](q));
      }
      prob.add_equalities(b.bnd_A[idx], b.bnd_b[idx], off);
    }
  prob.add_equalities(b.load_A, b.load_b);
  // Linear inequalities g . c (+ s) >= lo as one block: -g' c - s <= -lo.
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<double> rhs;
  // Constraint point j of vehicle i in segment k: sum_m W(j, m) c_m (W = b.weights(i)).
  auto add_ge_w = [&](const Eigen::MatrixXd& W, int i, int k, int j, const Vec3& g, double lo, int grp) {
    const int r = static_cast<int>(rhs.size());
    for (int m = 0; m < W.cols(); ++m)
      if (W(j, m) != 0.0)
        for (int a = 0; a < 3; ++a)
          if (g[a] != 0.0) trip.emplace_back(r, b.var(i, a, k, m), -g[a] * W(j, m));
    if (grp >= 0) trip.emplace_back(r, out.slack0 + grp, -1.0);
    rhs.push_back(-lo);
  };
  auto add_ge = [&](int i, int k, int j, const Vec3& g, double lo, int grp) { add_ge_w(b.weights(i), i, k, j, g, lo, grp); };
  // Second-order cone  scale |c| <= g . c + g0 (+ s).
  auto add_soc_w = [&](const Eigen::MatrixXd& W, int i, int k, int j, const Vec3& g, double g0, double scale, int grp) {
    std::vector<Eigen::Triplet<double>> t;
    Eigen::VectorXd bb = Eigen::VectorXd::Zero(4);
    for (int m = 0; m < W.cols(); ++m) {
      if (W(j, m) == 0.0) continue;
      for (int a = 0; a < 3; ++a) {
        if (g[a] != 0.0) t.emplace_back(0, b.var(i, a, k, m), -g[a] * W(j, m));
        t.emplace_back(1 + a, b.var(i, a, k, m), -scale * W(j, m));
      }
    }
    if (grp >= 0) t.emplace_back(0, out.slack0 + grp, -1.0);
    bb(0) = g0;
    SpMat A(4, prob.num_variables());
    A.setFromTriplets(t.begin(), t.end());
    prob.add_second_order_cone(A, bb);
  };
  auto add_soc = [&](int i, int k, int j, const Vec3& g, double g0, double scale, int grp) {
    add_soc_w(b.weights(i), i, k, j, g, g0, scale, grp);
  };
  const double Tmin = in.bounds.tension_min * (1.0 + st.tension_margin);
  const double Tmax = in.bounds.tension_max * (1.0 - st.tension_margin);
  for_each_point(b, [&](int q, int i, int k, int j) {  // |T| >= u . T >= T_min
    if (lazy && !LazyMask::kept(lazy->lower, q)) return;
    add_ge(i, k, j, lin.lower_dir[i][k], Tmin, elastic ? g_lower[k * n + i] : -1);
  });
  // sectors: per part of the segment (sector_pieces), on that part's control points (the lazy
  // rows left out: lazy)
  for_each_sector_row(b, sectors, lin, [&](int row, const Eigen::MatrixXd& W, int i, int k, int j, const Vec3& h) {
    if (lazy && !LazyMask::kept(lazy->sector, row)) return;
    add_ge_w(W, i, k, j, h, 0.0, elastic ? g_sector[k * n + i] : -1);
  });
  for_each_relative_row(b, lin, [&](int row, std::size_t q, int side, int j, const Eigen::MatrixXd& W) {
    if (lazy && !LazyMask::kept(lazy->relative, row)) return;
    const auto& r = lin.relative[q];
    const int grp = elastic ? g_rel[q] : -1;
    if (side < 0) {  // sphere form: h . (c_a,j - c_b,j) >= delta at the common degree (3.31)
      const int da = b.ncp(r.a) - 1, db = b.ncp(r.b) - 1, d = std::max(da, db);
      const Eigen::MatrixXd Ea = bernstein::elevation_matrix(da, d - da), Eb = bernstein::elevation_matrix(db, d - db);
      const int rr = static_cast<int>(rhs.size());
      for (int m = 0; m <= da; ++m)
        if (Ea(j, m) != 0.0)
          for (int ax = 0; ax < 3; ++ax) trip.emplace_back(rr, b.var(r.a, ax, r.segment, m), -Ea(j, m) * r.normal[ax]);
      for (int m = 0; m <= db; ++m)
        if (Eb(j, m) != 0.0)
          for (int ax = 0; ax < 3; ++ax) trip.emplace_back(rr, b.var(r.b, ax, r.segment, m), Eb(j, m) * r.normal[ax]);
      if (grp >= 0) trip.emplace_back(rr, out.slack0 + grp, -1.0);
      rhs.push_back(-r.delta);
      return;
    }
    if (lin.use_cone[q][side]) return;  // below, with the cones
    const int i = side == 0 ? r.a : r.b;
    const Vec3 g = side == 0 ? r.normal : Vec3(-r.normal);
    add_ge_w(W, i, r.segment, j, g, r.sine * Tmax, grp);
  });
  {
    SpMat A(static_cast<int>(rhs.size()), prob.num_variables());
    A.setFromTriplets(trip.begin(), trip.end());
    prob.add_inequalities(A, Eigen::Map<const Eigen::VectorXd>(rhs.data(), static_cast<int>(rhs.size())));
  }
  if (elastic) {
    for (int g = 0; g < nslack; ++g) {
      prob.add_bounds(out.slack0 + g, 0.0, kInf);
      prob.add_linear(out.slack0 + g, st.elastic_weight);
    }
  }
  for_each_point(b, [&](int q, int i, int k, int j) {  // |T| <= T_max
    if (lazy && !LazyMask::kept(lazy->upper, q)) return;
    add_soc(i, k, j, Vec3::Zero(), Tmax, 1.0, elastic ? g_upper[k * n + i] : -1);
  });
  // s |T_a| <= n . T_a, s |T_b| <= -n . T_b
  for_each_relative_row(b, lin, [&](int row, std::size_t q, int side, int j, const Eigen::MatrixXd& W) {
    if (side < 0 || !lin.use_cone[q][side] || (lazy && !LazyMask::kept(lazy->relative, row))) return;
    const auto& r = lin.relative[q];
    const int i = side == 0 ? r.a : r.b;
    const Vec3 g = side == 0 ? r.normal : Vec3(-r.normal);
    add_soc_w(W, i, r.segment, j, g, 0.0, r.sine, elastic ? g_rel[q] : -1);
  });
  return out;
}

// Problem 3 itself (not the elastic copy) with lazy rows (TensionSettings::lazy_sector_rows):
// the sector planes with an angular margin above lazy_sector_margin at the reference history,
// and the tension bounds its constraint points keep by more than lazy_bound_margin of the range,
// are left out; after each solve every row left out is evaluated at the solution, the violated
// ones are added and the problem is solved again. The reduced problem is a relaxation of the full
// one, so a solution that satisfies every row left out is the full problem's optimum, and an
// infeasible reduced problem proves the full one infeasible.
// The elastic copy likewise (every row then holds with its group's slack, so the check adds
// the slack of the row's group; the slacks of a reduced copy's optimum that satisfies every row
// are the full copy's).
struct Problem3Solve {
  ConvexResult sol;
  std::optional<Socp> elastic;  // the last problem solved, when elastic (for the diagnosis)
  int rounds = 0;          // re-solves that added rows
  int rows = 0, kept = 0;  // lazy-capable rows (sector planes, bound points x 2) and those imposed last
};

Problem3Solve solve_problem3(const TensionInput& in, const TensionSettings& st, const SocpBase& b,
                             const std::vector<SafeFlightSector>& sectors, const Linearization& lin,
                             const std::vector<PiecewiseBernstein>& ref, double cost_scale, bool elastic = false) {
  Problem3Solve out;
  int nsec = 0, npts = 0, nrel = 0;
  for_each_sector_row(b, sectors, lin, [&](int, const Eigen::MatrixXd&, int, int, int, const Vec3&) { ++nsec; });
  for_each_point(b, [&](int, int, int, int) { ++npts; });
  for_each_relative_row(b, lin, [&](int, std::size_t, int, int, const Eigen::MatrixXd&) { ++nrel; });
  out.rows = nsec + 2 * npts + nrel;
  LazyMask mask;
  mask.sector.assign(static_cast<std::size_t>(nsec), 1);
  mask.lower.assign(static_cast<std::size_t>(npts), 1);
  mask.upper.assign(static_cast<std::size_t>(npts), 1);
  mask.relative.assign(static_cast<std::size_t>(nrel), 1);
  const double Tmin = in.bounds.tension_min * (1.0 + st.tension_margin);
  const double Tmax = in.bounds.tension_max * (1.0 - st.tension_margin);
  const bool ref_ok = static_cast<int>(ref.size()) == b.n && [&] {
    for (int i = 0; i < b.n; ++i)
      if (ref[i].segments() != b.nB || ref[i].degree() + 1 != b.ncp(i)) return false;
    return true;
  }();
  if (st.lazy_sector_rows && ref_ok) {
    for_each_sector_row(b, sectors, lin, [&](int row, const Eigen::MatrixXd& W, int i, int k, int j, const Vec3& h) {
      const Vec3 c = (W.row(j) * ref[i].segment_control_points(k)).transpose();
      const double norm = c.norm() * h.norm();
      mask.sector[static_cast<std::size_t>(row)] = !(norm > 0.0) || h.dot(c) < st.lazy_sector_margin * norm ? 1 : 0;
    });
    const double band = st.lazy_bound_margin * (Tmax - Tmin);
    for_each_point(b, [&](int q, int i, int k, int j) {
      const Vec3 c = (b.weights(i).row(j) * ref[i].segment_control_points(k)).transpose();
      mask.lower[static_cast<std::size_t>(q)] = lin.lower_dir[i][k].dot(c) < Tmin + band ? 1 : 0;
      mask.upper[static_cast<std::size_t>(q)] = c.norm() > Tmax - band ? 1 : 0;
    });
    auto ref_cp = [&](int i, int k, int m) -> Vec3 { return ref[i].segment_control_points(k).row(m).transpose(); };
    for_each_relative_row(b, lin, [&](int row, std::size_t q, int side, int j, const Eigen::MatrixXd& W) {
      const auto [margin, size] = relative_row_margin(b, lin, Tmax, q, side, j, W, ref_cp);
      mask.relative[static_cast<std::size_t>(row)] = !(size > 0.0) || margin < st.lazy_relative_margin * size ? 1 : 0;
    });
  }
  auto count = [](const std::vector<char>& v) { return static_cast<int>(std::count(v.begin(), v.end(), 1)); };
  auto keep_all = [&] {
    for (auto* v : {&mask.sector, &mask.lower, &mask.upper, &mask.relative}) std::fill(v->begin(), v->end(), 1);
  };
  // a row left out counts as satisfied within the solver's own feasibility tolerance
  const double tol = st.socp.tol_feas * std::max(1.0, in.bounds.tension_max);
  auto point = [&](const Eigen::MatrixXd& W, int i, int k, int j) {
    Vec3 c = Vec3::Zero();
    for (int m = 0; m < W.cols(); ++m)
      if (W(j, m) != 0.0)
        for (int a = 0; a < 3; ++a) c[a] += W(j, m) * out.sol.x(b.var(i, a, k, m));
    return c;
  };
  // the elastic copy's slack groups per row family (build_socp's group order)
  std::vector<int> g_lower(static_cast<std::size_t>(b.n * b.nB), -1), g_upper(g_lower), g_sector(g_lower), g_rel;
  int slack0 = -1;
  // A reduced problem gets about the iterations a full solve needs (measured: 13-30): an
  // infeasible reduced problem can take Clarabel its whole budget (200 iterations) to certify.
  // Its certificate, also at reduced accuracy ("almost primal infeasible" at the cap), is taken
  // as the answer (a wrong one can only cost an attempt: a solution is always checked against
  // every row and the dense checker); anything else is left to the full problem.
  constexpr int kReducedMaxIter = 35;
  ConvexSettings reduced = st.socp;
  reduced.max_iter = std::min(st.socp.max_iter, kReducedMaxIter);
  auto solve = [&] {
    Socp p = build_socp(in, st, b, sectors, lin, elastic, cost_scale, &mask);
    ConvexSettings cs = out.kept == out.rows ? st.socp : reduced;
    // No inequality left (every row has room at the reference): the interior-point method stops
    // at its first point, which is the equality-constrained optimum of one regularized KKT
    // solve; without refinement (st.socp) that one is off by the regularization.
    if (out.kept == 0 && !elastic) cs.refine_max_iter = std::max(cs.refine_max_iter, 10);
    out.sol = p.prob.solve(cs);
    if (!elastic) return;
    slack0 = p.slack0;
    g_rel.clear();
    for (std::size_t g = 0; g < p.groups.size(); ++g) {
      const Group& gr = p.groups[g];
      const std::size_t ki = static_cast<std::size_t>(gr.segment * b.n + gr.a);
      switch (gr.family) {
        case Family::LowerBound: g_lower[ki] = static_cast<int>(g); break;
        case Family::UpperBound: g_upper[ki] = static_cast<int>(g); break;
        case Family::Sector: g_sector[ki] = static_cast<int>(g); break;
        default: g_rel.push_back(static_cast<int>(g));
      }
    }
    out.elastic.emplace(std::move(p));
  };
  auto slack = [&](int g) { return elastic && g >= 0 ? std::max(0.0, out.sol.x(slack0 + g)) : 0.0; };
  auto ki = [&](int k, int i) { return static_cast<std::size_t>(k * b.n + i); };
  for (int round = 0;; ++round) {
    if (round >= st.lazy_max_rounds) keep_all();
    out.kept = count(mask.sector) + count(mask.lower) + count(mask.upper) + count(mask.relative);
    solve();
    if (out.kept == out.rows || out.sol.status == Status::Infeasible) return out;
    if (st.socp.cancel && st.socp.cancel->load() != 0) return out;  // no longer needed
    if (!out.sol.ok()) {  // no clear answer from the reduced problem: the full one decides
      keep_all();
      out.kept = out.rows;
      solve();
      return out;
    }
    int added = 0;
    for_each_sector_row(b, sectors, lin, [&](int row, const Eigen::MatrixXd& W, int i, int k, int j, const Vec3& h) {
      char& kept = mask.sector[static_cast<std::size_t>(row)];
      if (!kept && h.dot(point(W, i, k, j)) + slack(g_sector[ki(k, i)]) < -tol * h.norm()) kept = 1, ++added;
    });
    for_each_point(b, [&](int q, int i, int k, int j) {
      char& lo = mask.lower[static_cast<std::size_t>(q)];
      char& hi = mask.upper[static_cast<std::size_t>(q)];
      if (lo && hi) return;
      const Vec3 c = point(b.weights(i), i, k, j);
      if (!lo && lin.lower_dir[i][k].dot(c) + slack(g_lower[ki(k, i)]) < Tmin - tol) lo = 1, ++added;
      if (!hi && c.norm() > Tmax + slack(g_upper[ki(k, i)]) + tol) hi = 1, ++added;
    });
    auto sol_cp = [&](int i, int k, int m) -> Vec3 {
      return Vec3(out.sol.x(b.var(i, 0, k, m)), out.sol.x(b.var(i, 1, k, m)), out.sol.x(b.var(i, 2, k, m)));
    };
    for_each_relative_row(b, lin, [&](int row, std::size_t q, int side, int j, const Eigen::MatrixXd& W) {
      char& kept = mask.relative[static_cast<std::size_t>(row)];
      const double s = elastic && q < g_rel.size() ? slack(g_rel[q]) : 0.0;
      if (!kept && relative_row_margin(b, lin, Tmax, q, side, j, W, sol_cp).first + s < -tol) kept = 1, ++added;
    });
    if (added == 0) return out;
    ++out.rounds;
  }
}

// Tension histories from a solution vector: T_2..T_n as solved, T_1 from (3.21) (exactly
// consistent with the load equation).
std::vector<PiecewiseBernstein> extract_tensions(const TensionInput& in, const SocpBase& b, const Eigen::VectorXd& x) {
  std::vector<Eigen::MatrixXd> cps;
  std::vector<PiecewiseBernstein> T(b.n);
  for (int i = 1; i < b.n; ++i) {
    Eigen::MatrixXd c(b.NT, 3);
    for (int a = 0; a < 3; ++a) c.col(a) = x.segment(b.var(i, a, 0, 0), b.NT);
    cps.push_back(c);
    T[i] = PiecewiseBernstein(b.lay, c);
  }
  T[0] = PiecewiseBernstein(b.lay1, first_tension_all(in.load, cps, b.lay, in.load_mass, in.gravity));
  return T;
}

// Formation references for Problem 3 are fitted per segment at kFitPoints equally spaced points.
constexpr int kFitPoints = 24;

// f = m_L (a_L + g e3) at the fit points (index k * kFitPoints + r for segment k, point r).
std::vector<Vec3> load_force_at_fit_points(const TensionInput& in, const SocpBase& b) {
  std::vector<Vec3> f(static_cast<std::size_t>(b.nB * kFitPoints));
  for (int k = 0; k < b.nB; ++k)
    for (int r = 0; r < kFitPoints; ++r)
      f[static_cast<std::size_t>(k * kFitPoints + r)] =
          in.load_mass * (in.load.evaluate3((k + static_cast<double>(r) / (kFitPoints - 1)) * b.lay.segment_duration, 2) +
                          in.gravity * Vec3::UnitZ());
  return f;
}

// Least-squares fit, per segment and at each vehicle's degree, of target(i, q) -> the tension of
// vehicle i at fit point q (indexed as in load_force_at_fit_points).
template <class Target>
std::vector<PiecewiseBernstein> fit_reference(const SocpBase& b, Target&& target) {
  std::vector<PiecewiseBernstein> out(static_cast<std::size_t>(b.n));
  for (int i = 0; i < b.n; ++i) {
    const PiecewiseLayout& lay = i == 0 ? b.lay1 : b.lay;
    const int d = lay.degree;
    Eigen::MatrixXd B(kFitPoints, d + 1), Y(kFitPoints, 3), cp(lay.coeffs_per_axis(), 3);
    for (int r = 0; r < kFitPoints; ++r)
      B.row(r) = bernstein::basis(d, static_cast<double>(r) / (kFitPoints - 1)).transpose();
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(B);
    for (int k = 0; k < b.nB; ++k) {
      for (int r = 0; r < kFitPoints; ++r) Y.row(r) = target(i, static_cast<std::size_t>(k * kFitPoints + r)).transpose();
      cp.middleRows(lay.index(k, 0), d + 1) = qr.solve(Y);
    }
    out[static_cast<std::size_t>(i)] = PiecewiseBernstein(lay, cp);
  }
  return out;
}

// The start formation carried rigidly along the load: at every instant rotated so that its axis
// follows f = m_L (a_L + g e3) and scaled so that the tensions sum to f (the load equation holds
// exactly, every pairwise angle is the formation's). Fitted per segment by least squares at the
// degree of each vehicle's history; a linearization point for Problem 3 when Algorithm 5 found no
// feasible sample (the sampling centres leave all of the load's inertia to T_1).
std::vector<PiecewiseBernstein> rigid_formation(const TensionInput& in, const SocpBase& b) {
  double sin_sum = 0.0;  // sum_i q_i . e3 of the formation (its sum is vertical by symmetry)
  for (const auto& T : in.start_tension) sin_sum += T.normalized().z();
  // |f| and the rotation e3 -> f / |f| at the fit points (shared by all vehicles)
  const std::vector<Vec3> f = load_force_at_fit_points(in, b);
  std::vector<Eigen::Quaterniond> rot(f.size(), Eigen::Quaterniond::Identity());
  for (std::size_t q = 0; q < f.size(); ++q)
    if (f[q].z() > 0.0) rot[q] = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), f[q].normalized());
  return fit_reference(b, [&](int i, std::size_t q) {
    return Vec3(f[q].norm() / sin_sum * (rot[q] * in.start_tension[i].normalized()));
  });
}

// The start formation's directions kept fixed and only the magnitudes changed, by the least
// change that makes the tensions sum to f = m_L (a_L + g e3) (t = t0 + Q'(QQ')^-1 (f - Q t0),
// Q the unit directions), clamped to the tension range. Every pairwise angle and every
// elevation stays the formation's; the load's inertia is shared by all cables. Fitted per
// segment like rigid_formation. A linearization point for Problem 3 when the team cannot tilt
// (the formation's elevation near beta_min, or sectors at beta_min next to obstacles).
std::vector<PiecewiseBernstein> fixed_direction_formation(const TensionInput& in, const SocpBase& b, double tmin,
                                                          double tmax) {
  const int n = b.n;
  Eigen::MatrixXd Q(3, n);
  Eigen::VectorXd t0(n);
  for (int i = 0; i < n; ++i) {
    t0(i) = in.start_tension[i].norm();
    Q.col(i) = in.start_tension[i] / t0(i);
  }
  const Eigen::LDLT<Eigen::Matrix3d> Gf(Q * Q.transpose());
  const std::vector<Vec3> f = load_force_at_fit_points(in, b);
  std::vector<Eigen::VectorXd> mags(f.size());
  for (std::size_t q = 0; q < f.size(); ++q)
    mags[q] = (t0 + Q.transpose() * Gf.solve(f[q] - Q * t0)).cwiseMax(tmin).cwiseMin(tmax);
  return fit_reference(b, [&](int i, std::size_t q) { return Vec3(mags[q](i) * Q.col(i)); });
}

// A formation whose directions follow the load's velocity v at each fit point (directions(v):
// 3 x n unit columns), with the magnitudes the least change from the start ones that carries
// f = m_L (a_L + g e3): t = t0 + Q'(QQ' + damping I)^-1 (f - Q t0), clamped to the tension range.
// Fitted per segment like rigid_formation.
template <class Directions>
std::vector<PiecewiseBernstein> velocity_shaped_formation(const TensionInput& in, const SocpBase& b, double tmin,
                                                          double tmax, double damping, Directions&& directions) {
  const int n = b.n;
  const std::vector<Vec3> f = load_force_at_fit_points(in, b);
  std::vector<Eigen::MatrixXd> dirs(f.size());
  std::vector<Eigen::VectorXd> mags(f.size());
  Eigen::VectorXd t0(n);
  for (int i = 0; i < n; ++i) t0(i) = in.start_tension[i].norm();
  for (int k = 0; k < b.nB; ++k)
    for (int r = 0; r < kFitPoints; ++r) {
      const std::size_t q = static_cast<std::size_t>(k * kFitPoints + r);
      Eigen::MatrixXd Q =
          directions(Vec3(in.load.evaluate3((k + static_cast<double>(r) / (kFitPoints - 1)) * b.lay.segment_duration, 1)));
      Eigen::Matrix3d G = Q * Q.transpose();
      if (damping > 0.0) G += damping * Eigen::Matrix3d::Identity();
      mags[q] = (t0 + Q.transpose() * G.ldlt().solve(f[q] - Q * t0)).cwiseMax(tmin).cwiseMin(tmax);
      dirs[q] = std::move(Q);
    }
  return fit_reference(b, [&](int i, std::size_t q) { return Vec3(mags[q](i) * dirs[q].col(i)); });
}

// The start formation stretched along the load's horizontal velocity u and narrowed across it:
// each cable's horizontal part h = a u + c w (w = e3 x u) becomes (a / s') u + (c s') w with
// s' = 1 - (1 - s) sigma, sigma = min(1, |v_h| / 0.3 m/s) (regular at rest: start and goal),
// its vertical part rescaled to keep a unit direction (horizontal part capped at cos(beta_min)).
// Magnitudes as in fixed_direction_formation: the least change that carries f = m_L (a_L + g e3).
// A linearization point for passages narrower than the regular formation (docs/team_tension.md).
std::vector<PiecewiseBernstein> stretched_formation(const TensionInput& in, const SocpBase& b, double s, double tmin,
                                                    double tmax) {
  const int n = b.n;
  const double hmax = 0.98 * std::cos(in.bounds.beta_min);  // a little above beta_min
  return velocity_shaped_formation(in, b, tmin, tmax, 0.0, [&](const Vec3& v) {
    const double speed = v.head<2>().norm();
    const double sq = 1.0 - (1.0 - s) * std::min(1.0, speed / 0.3);
    const Vec3 u = speed > 1e-9 ? Vec3(v.x() / speed, v.y() / speed, 0.0) : Vec3::UnitX();
    const Vec3 w(-u.y(), u.x(), 0.0);
    Eigen::MatrixXd Q(3, n);
    for (int i = 0; i < n; ++i) {
      const Vec3 d0 = in.start_tension[i].normalized();
      Vec3 h = (d0.dot(u) / sq) * u + (d0.dot(w) * sq) * w;
      if (h.norm() > hmax) h *= hmax / h.norm();
      Q.col(i) = h + std::sqrt(std::max(0.0, 1.0 - h.squaredNorm())) * Vec3::UnitZ();
    }
    return Q;
  });
}

// Directions of a team in file along u (unit, horizontal), w = e3 x u across: slot k of n at the
// along-track angle theta_k (evenly spaced within the elevation limit, from the front) and the
// across-track angle +-phi alternately (zero when a straight file keeps the separation), the
// smallest phi (1 deg steps) that keeps every pair `angle` apart. Empty when none does.
std::vector<Vec3> file_directions(int n, double angle, double beta_min, const Vec3& u) {
  const Vec3 w(-u.y(), u.x(), 0.0);
  const double theta_max = std::min(0.5 * M_PI - beta_min - 0.02, 0.5 * (n - 1) * (angle + 0.02));
  std::vector<Vec3> q(static_cast<std::size_t>(n));
  for (double phi = 0.0; phi <= 0.5 * M_PI - beta_min; phi += M_PI / 180) {
    for (int k = 0; k < n; ++k) {
      const double th = n == 1 ? 0.0 : theta_max * (1.0 - 2.0 * k / (n - 1));
      const double ph = (k % 2 ? -phi : phi) * (n > 1 ? 1.0 : 0.0);
      q[static_cast<std::size_t>(k)] = (std::tan(th) * u + std::tan(ph) * w + Vec3::UnitZ()).normalized();
    }
    double worst = kInf, lowest = kInf;
    for (int a = 0; a < n; ++a) {
      lowest = std::min(lowest, std::asin(std::clamp(q[a].z(), -1.0, 1.0)));
      for (int c = a + 1; c < n; ++c) worst = std::min(worst, std::acos(std::clamp(q[a].dot(q[c]), -1.0, 1.0)));
    }
    if (lowest < beta_min) break;
    if (worst >= angle) return q;
  }
  return {};
}

// The team in file (one behind the other along the load's horizontal velocity, alternating a
// little across it when a straight file would bring neighbours closer than the separation),
// blended in with the speed like stretched_formation (regular at rest). Vehicles keep their
// order along the start->goal heading (the leader in front). Magnitudes: the least change that
// carries f = m_L (a_L + g e3) (damped: a straight file has no lateral authority). A
// linearization point for windows barely wider than one vehicle (docs/team_tension.md). Empty
// when the file does not fit between the separation and beta_min.
std::vector<PiecewiseBernstein> file_formation(const TensionInput& in, const SocpBase& b, double angle, double tmin,
                                               double tmax) {
  const int n = b.n;
  const Vec3 heading = (in.load.evaluate3(in.load.duration()) - in.load.evaluate3(0.0)).cwiseProduct(Vec3(1, 1, 0));
  const Vec3 u0 = heading.norm() > 1e-9 ? Vec3(heading.normalized()) : Vec3::UnitX();
  const Vec3 w0(-u0.y(), u0.x(), 0.0);
  // the file in its own frame (x along the track, y across, z up), computed once
  std::vector<Vec3> local = file_directions(n, angle, in.bounds.beta_min, Vec3::UnitX());
  if (local.empty()) return {};
  // slots front to back by the start formation's along-track coordinate; the across-track
  // alternation matched to the start formation's sides (mirrored once when they disagree)
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int c) {
    return in.start_tension[a].normalized().dot(u0) > in.start_tension[c].normalized().dot(u0) + 1e-9;
  });
  double side = 0.0;
  for (int k = 0; k < n; ++k) side += (k % 2 ? -1.0 : 1.0) * in.start_tension[order[k]].normalized().dot(w0);
  if (side < 0.0)
    for (auto& d : local) d.y() = -d.y();
  std::vector<int> slot(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) slot[order[k]] = k;
  return velocity_shaped_formation(in, b, tmin, tmax, 1e-3, [&](const Vec3& v) {
    const double speed = v.head<2>().norm();
    const double sigma = std::min(1.0, speed / 0.3);
    Vec3 u = speed > 1e-9 ? Vec3(v.x() / speed, v.y() / speed, 0.0) : u0;
    if (u.dot(u0) < 0.0) u = -u;  // keep the order: the file turns, it does not reverse
    const Vec3 w(-u.y(), u.x(), 0.0);
    Eigen::MatrixXd Q(3, n);
    for (int i = 0; i < n; ++i) {
      const Vec3& f = local[static_cast<std::size_t>(slot[i])];
      const Vec3 d0 = in.start_tension[i].normalized();
      Vec3 blended;
      for (int a = 0; a < 3; ++a) blended[a] = (1.0 - sigma) * d0[a] + sigma * (f.x() * u[a] + f.y() * w[a] + (a == 2 ? f.z() : 0.0));
      const double norm = blended.norm();
      for (int a = 0; a < 3; ++a) Q(a, i) = blended[a] / norm;
    }
    return Q;
  });
}

ElasticDiagnosis diagnose(const Socp& e, const ConvexResult& r) {
  ElasticDiagnosis d;
  d.ran = true;
  d.solved = r.ok();
  if (!d.solved) return d;
  for (std::size_t g = 0; g < e.groups.size(); ++g) {
    const double s = std::max(0.0, r.x(e.slack0 + static_cast<int>(g)));
    d.total_slack += s;
    if (s > d.max_slack) {
      d.max_slack = s;
      d.family = family_name(e.groups[g].family);
      d.segment = e.groups[g].segment;
      d.vehicle_a = e.groups[g].a;
      d.vehicle_b = e.groups[g].b;
    }
  }
  return d;
}

}  // namespace

std::string ElasticDiagnosis::describe() const {
  if (!ran) return "no elastic diagnosis";
  if (!solved) return "the elastic copy of Problem 3 did not solve";
  if (max_slack <= 0.0) return "the elastic copy of Problem 3 needs no relaxation";
  const std::string who = vehicle_b >= 0 ? fmt::format("vehicles {} and {}", vehicle_a + 1, vehicle_b + 1)
                                         : fmt::format("vehicle {}", vehicle_a + 1);
  return fmt::format("blocked by the {} of {} in segment {} (the elastic copy relaxes it by {:.3g} N; {:.3g} N in all)",
                     family, who, segment, max_slack, total_slack);
}

TensionResult plan_tensions(const TensionInput& in, const TensionSettings& st) {
  validate(in, st);
  const auto t_start = Clock::now();
  TensionResult res;
  const int n = in.vehicles;
  const int nB = in.load.segments();
  const double Tseg = in.load.layout().segment_duration;
  PiecewiseLayout lay;
  lay.segments = nB;
  lay.degree = st.degree;
  lay.segment_duration = Tseg;
  const int d1 = first_degree(in.load.degree(), st.degree);
  PiecewiseLayout lay1 = lay;
  lay1.degree = d1;
  const double l = in.cable_length;

  // ---- SFS (3.22)-(3.26) (they depend on the load only; Algorithm 5 fits its centres to them) ----
  auto t0 = Clock::now();
  double zmax = -kInf, zmin = kInf;
  for (int s = 0; s <= 100; ++s) {
    const double z = in.load.evaluate3(in.load.duration() * s / 100).z();
    zmax = std::max(zmax, z);
    zmin = std::min(zmin, z);
  }
  // Horizontally, only what lies within reach of the load path matters (cable, vehicle and 2 m).
  Eigen::Vector2d path_lo = in.load.evaluate3(0.0).head<2>(), path_hi = path_lo;
  for (int s = 0; s <= 200; ++s) {
    const Eigen::Vector2d p = in.load.evaluate3(in.load.duration() * s / 200).head<2>();
    path_lo = path_lo.cwiseMin(p);
    path_hi = path_hi.cwiseMax(p);
  }
  const double reach = l + in.vehicle_radius + 2.0;
  auto surface = obstacle_surface_points(in.obstacles, st.point_spacing, zmin - 0.5, zmax + l + 0.5,
                                         path_lo.array() - reach, path_hi.array() + reach);
  if (in.world.has_bounds) {  // the world's side walls and ceiling near the load path
    Vec3 lo = in.load.evaluate3(0.0), hi = lo;
    for (int s = 0; s <= 200; ++s) {
      const Vec3 p = in.load.evaluate3(in.load.duration() * s / 200);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double reach = l + in.vehicle_radius + 0.5;
    lo = (lo.array() - reach).matrix().cwiseMax(in.world.lower);
    hi = (hi.array() + reach).matrix().cwiseMin(in.world.upper);
    const double h = st.point_spacing;
    for (int ax = 0; ax < 3; ++ax)
      for (int side = 0; side < 2; ++side) {
        if (ax == 2 && side == 0) continue;  // the floor is below the load: never in a sector
        const double w = side ? in.world.upper[ax] : in.world.lower[ax];
        if (w < lo[ax] - 1e-9 || w > hi[ax] + 1e-9) continue;
        const int u = (ax + 1) % 3, v = (ax + 2) % 3;
        for (double a = lo[u]; a <= hi[u] + 1e-9; a += h)
          for (double b = lo[v]; b <= hi[v] + 1e-9; b += h) {
            Vec3 p;
            p[ax] = w;
            p[u] = a;
            p[v] = b;
            surface.push_back(p);
          }
      }
  }
  // The map's own points in that region (map_points.cpp), last: they are balls of the map's
  // radius (relative_obstacles adds it to their clearances).
  const std::size_t first_ball = surface.size();
  if (in.map)
    append_map_points(*in.map, st.point_spacing, Vec3(path_lo.x() - reach, path_lo.y() - reach, zmin - 0.5),
                      Vec3(path_hi.x() + reach, path_hi.y() + reach, zmax + l + 0.5), surface);
  const double ball_radius = in.map ? in.map->radius() : 0.0;
  const int P = std::max(1, st.sector_pieces);
  res.sectors.resize(static_cast<std::size_t>(nB * P));
  std::vector<char> sector_ok(res.sectors.size(), 1);
  std::vector<SectorObstacles> part_obstacles(res.sectors.size());  // kept for the free cones
  auto sector_job = [&](int q) {
    auto& s = res.sectors[q];
    s.segment = q / P;
    s.t0 = (s.segment + static_cast<double>(q % P) / P) * Tseg;
    s.t1 = (s.segment + static_cast<double>(q % P + 1) / P) * Tseg;
    auto& ob = part_obstacles[q];
    ob = relative_obstacles(surface, in.load, s.t0, s.t1, in, st, first_ball, ball_radius);
    s.free_space = ob.direction.empty();
    sector_ok[q] = build_safe_flight_sector(ob, st.sector_vertices, in.bounds.beta_min, st.sector_dbeta, s) ? 1 : 0;
  };
  parallel_for(static_cast<int>(res.sectors.size()), st.threads, sector_job);
  for (std::size_t q = 0; q < res.sectors.size(); ++q)
    if (!sector_ok[q]) {
      res.status = Status::Infeasible;
      res.failed_stage = TensionStage::Sectors;
      res.message = fmt::format("safe flight sector of segment {}: obstacle directly above the load", res.sectors[q].segment);
      res.timing.sectors_ms = ms_since(t0);
      res.timing.total_ms = ms_since(t_start);
      return res;
    }
  res.timing.sectors_ms = ms_since(t0);
  const TensionResult with_sectors = res;
  const SocpBase base = make_socp_base(in, st, lay, lay1);

  // One attempt: Algorithm 5 (centres fitted to the sectors, or the seed's shifted start offsets),
  // Problem 3 linearized around its result; when that is infeasible, sequential elastic passes:
  // the elastic copy (always feasible) says which constraints block, its solution is the next
  // linearization point, until the relaxation vanishes and the real Problem 3 is solved there.
  auto attempt = [&](bool fit, RelativeSectorForm form) -> TensionResult {
    TensionResult r = with_sectors;
    r.centres_fitted = fit;
    auto t = Clock::now();
    SamplingOutcome init = sample_tensions(in, st, lay, fit ? &r.sectors : nullptr);
    r.timing.sampling_ms = ms_since(t);
    r.samples = st.samples;
    r.improving_samples = init.improving;
    r.initial = init.best;
    r.initial_feasible = init.feasible;
    r.initial_cost = init.feasible ? history_cost(init.best, st.cost_order) : init.cost;
    if (!init.feasible && st.require_feasible_initialization) {
      r.status = Status::Infeasible;
      r.failed_stage = TensionStage::Sampling;
      r.message = fmt::format("tension sampling: none of {} samples is collision-free", st.samples);
      return r;
    }
    const bool sphere = form == RelativeSectorForm::Sphere || (form == RelativeSectorForm::Auto && n == 3);
    t = Clock::now();
    // Linearization point: Algorithm 5's result (its feasible sample, or its sampling centres);
    // when that has no feasible sample and Problem 3 is infeasible around the centres, the
    // formation carried rigidly along the load (rigid_reference) is tried next.
    Linearization lin = linearize(in, st, base, r.sectors, part_obstacles, init.best, st.max_margin_linearization && init.feasible, sphere);
    std::vector<PiecewiseBernstein> lin_ref = init.best;  // the reference lin was built around
    r.timing.sectors_ms += ms_since(t);
    const double cost_scale = std::max(1e-9, history_cost(init.best, st.cost_order));
    auto keep = [&](const ConvexResult& sol) {  // the last solve and its linearization
      r.socp = sol;
      r.relative = lin.relative;
      r.separation_angle = lin.separation_angle;
      r.relative_sphere_radius = lin.sphere_radius;
    };
    auto finish_solved = [&](const ConvexResult& sol) {
      keep(sol);
      r.tensions = extract_tensions(in, base, sol.x);
      r.cost = history_cost(r.tensions, st.cost_order);
      r.status = Status::Solved;
      r.failed_stage = TensionStage::None;
      r.message = "solved";
    };
    t = Clock::now();
    // The counters of one solve of Problem 3: a pass, and its lazy re-solves; the rows are
    // those of the real problem (not of the elastic copy).
    auto account = [&](const Problem3Solve& p, bool real) {
      ++r.socp_passes;
      r.lazy_rounds += p.rounds;
      r.socp_passes += p.rounds;
      if (!real) return;
      r.sector_rows = p.rows;
      r.sector_rows_kept = p.kept;
    };
    auto solve = [&](const std::vector<PiecewiseBernstein>& ref) {
      const Problem3Solve p = solve_problem3(in, st, base, r.sectors, lin, ref, cost_scale);
      account(p, true);
      return p.sol;
    };
    // The linearization points, in order: Algorithm 5's result, then (when it has no feasible
    // sample) the formation references: fixed directions with shared magnitudes, rigidly tilted,
    // stretched, in single file. The first whose Problem 3 solves is taken. With two threads they
    // are solved two at a time, side by side (Clarabel runs on one core): the same answer and
    // counters as one after the other, in the time of the slower of the two (a large team's
    // Problem 3 around the centres is almost always infeasible, and takes its 35 iterations to
    // say so: six vehicles spent ~400 ms there before the fixed-direction reference solved).
    const double tlo = in.bounds.tension_min * (1.0 + st.tension_margin);
    const double thi = in.bounds.tension_max * (1.0 - st.tension_margin);
    const int nstretch = static_cast<int>(st.stretch_factors.size());
    const double sep = std::min(0.999 * 2 * l, in.min_separation + st.separation_margin);
    const double file_angle = 2.0 * std::asin(sep / (2.0 * l)) + st.file_angle_margin;
    std::vector<int> order{-1};  // -1: Algorithm 5's result; 0.. the references (which)
    if (!init.feasible && st.rigid_reference)
      for (int which = st.fixed_direction_reference ? 0 : 1; which < 2 + nstretch + (st.file_reference ? 1 : 0); ++which)
        order.push_back(which);
    if (st.references_first && order.size() > 1) std::swap(order[0], order[1]);
    auto reference = [&](int which) -> std::vector<PiecewiseBernstein> {
      return which == 0   ? fixed_direction_formation(in, base, tlo, thi)
             : which == 1 ? rigid_formation(in, base)
             : which < 2 + nstretch
                 ? stretched_formation(in, base, st.stretch_factors[static_cast<std::size_t>(which - 2)], tlo, thi)
                 : file_formation(in, base, file_angle, tlo, thi);
    };
    struct Candidate {
      Linearization lin;
      std::vector<PiecewiseBernstein> ref;
      Problem3Solve p;
      std::exception_ptr error;
    };
    const int batch = resolve_threads(st.threads) >= 2 ? 2 : 1;
    ConvexResult sol;  // the first linearization point's solve: its message is reported
    bool first = true;
    r.socp_passes = 0;
    for (std::size_t next = 0; next < order.size();) {
      std::vector<Candidate> cands;
      t = Clock::now();
      while (next < order.size() && static_cast<int>(cands.size()) < batch) {
        const int which = order[next++];
        if (which < 0) {
          cands.push_back({lin, init.best, {}, nullptr});
          continue;
        }
        auto ref = reference(which);
        if (ref.empty()) continue;  // no file fits between the separation and beta_min
        cands.push_back({linearize(in, st, base, r.sectors, part_obstacles, ref, st.max_margin_linearization, sphere),
                         std::move(ref), {}, nullptr});
      }
      r.timing.sectors_ms += ms_since(t);  // the references and their linearizations
      if (cands.empty()) break;
      t = Clock::now();
      // A candidate that solves makes the later ones of its batch moot: they are cancelled.
      // Errors are kept per candidate (not left to parallel_for): a later candidate's error
      // counts only when the earlier ones fail, as in the serial order.
      std::array<std::atomic<int>, 2> cancel{};
      parallel_for(static_cast<int>(cands.size()), st.threads, [&](int c) {
        Candidate& cd = cands[static_cast<std::size_t>(c)];
        try {
          TensionSettings sc = st;
          if (cands.size() > 1) sc.socp.cancel = &cancel[static_cast<std::size_t>(c)];
          cd.p = solve_problem3(in, sc, base, r.sectors, cd.lin, cd.ref, cost_scale);
          if (cd.p.sol.ok())
            for (std::size_t later = static_cast<std::size_t>(c) + 1; later < cancel.size(); ++later) cancel[later] = 1;
        } catch (...) {
          cd.error = std::current_exception();
        }
      });
      r.timing.socp_ms += ms_since(t);
      for (Candidate& cd : cands) {  // in order, as if solved one after the other
        if (cd.error) std::rethrow_exception(cd.error);
        account(cd.p, true);
        lin = std::move(cd.lin);
        lin_ref = std::move(cd.ref);
        if (first) sol = cd.p.sol;
        const bool was_first = first;
        first = false;
        if (!cd.p.sol.ok()) continue;
        finish_solved(cd.p.sol);
        if (was_first && st.always_diagnose) {  // tests: the elastic copy of a feasible problem relaxes nothing
          const Socp e = build_socp(in, st, base, r.sectors, lin, true, cost_scale);
          r.diagnosis = diagnose(e, e.prob.solve(st.socp));
        }
        return r;
      }
    }
    std::string first_message = sol.message;
    for (int pass = 0; pass < st.sequential_passes; ++pass) {
      t = Clock::now();
      Problem3Solve ep = solve_problem3(in, st, base, r.sectors, lin, lin_ref, cost_scale, true);
      account(ep, false);
      const ConvexResult& er = ep.sol;
      r.diagnosis = diagnose(*ep.elastic, er);
      r.timing.socp_ms += ms_since(t);
      if (!er.ok()) break;
      const auto ref = extract_tensions(in, base, er.x);
      t = Clock::now();
      lin = linearize(in, st, base, r.sectors, part_obstacles, ref, true, sphere);
      lin_ref = ref;
      r.timing.sectors_ms += ms_since(t);
      if (r.diagnosis.total_slack > st.elastic_tolerance) continue;
      // relaxation gone: the real problem around the elastic solution
      t = Clock::now();
      sol = solve(ref);
      r.timing.socp_ms += ms_since(t);
      if (sol.ok()) {
        finish_solved(sol);
        return r;
      }
    }
    keep(sol);
    r.status = sol.status == Status::Solved ? Status::Infeasible : sol.status;
    r.failed_stage = TensionStage::Socp;
    r.message = fmt::format("tension SOCP (Problem 3): {}; {}", first_message, r.diagnosis.describe());
    return r;
  };
  // Multi-start (docs/team_tension.md): the sector-fitted formation, then the shifted start one,
  // then (3 vehicles) the seed's relative sectors.
  std::vector<std::pair<bool, RelativeSectorForm>> plan{{st.centre_fit != CentreFit::Never, st.relative_form}};
  if (st.centre_fit == CentreFit::Retry) plan.emplace_back(false, st.relative_form);
  if (st.retry_seed_relative_sectors && n == 3 && st.relative_form == RelativeSectorForm::Planes)
    plan.emplace_back(false, RelativeSectorForm::Sphere);
  TensionResult out;
  TensionTimings sum;
  int passes = 0, lazy = 0;
  std::string messages;
  for (std::size_t q = 0; q < plan.size(); ++q) {
    out = attempt(plan[q].first, plan[q].second);
    out.attempts = static_cast<int>(q) + 1;
    sum.sampling_ms += out.timing.sampling_ms;
    sum.sectors_ms += out.timing.sectors_ms - (q > 0 ? with_sectors.timing.sectors_ms : 0.0);
    sum.socp_ms += out.timing.socp_ms;
    passes += out.socp_passes;
    lazy += out.lazy_rounds;
    if (out.failed_stage != TensionStage::Socp) break;  // solved, or a failure a restart cannot fix
    messages += (messages.empty() ? "" : " | ") + out.message;
  }
  out.timing.sampling_ms = sum.sampling_ms;
  out.timing.sectors_ms = sum.sectors_ms;
  out.timing.socp_ms = sum.socp_ms;
  out.socp_passes = passes;
  out.lazy_rounds = lazy;
  if (!out.ok() && out.attempts > 1) out.message = fmt::format("{} attempts: {}", out.attempts, messages);
  out.timing.total_ms = ms_since(t_start);
  return out;
}

}  // namespace slung::team
