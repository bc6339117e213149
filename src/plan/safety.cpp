#include "slung/plan/safety.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "slung/core/error.hpp"
#include "slung/geometry/minkowski.hpp"

namespace slung::plan {

using model::Idx;
using model::State;

namespace {
// The first-order model's axis, for a SafetyModel built without one (needs no model instance).
class FirstOrderAxis final : public ThrustAxis {
 public:
  void axis(const State& x, const model::Input* u, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
            Mat3* dn_du) const override {
    model::SlungFirstOrder::thrust_axis(x, u, n, dn_dtail, dn_du);
  }
  bool from_input() const override { return false; }
};
const FirstOrderAxis kFirstOrderAxis;
}  // namespace

void flight_slab(const Scenario& sc, double& z_lo, double& z_hi) {
  z_lo = sc.world.floor_z();
  // The slab the system flies in: the world's, else from the floor to 10 m, or higher when start
  // or goal (with the vehicle a cable length above the load) are higher.
  z_hi = sc.world.has_bounds ? sc.world.upper.z()
                             : std::max(z_lo + 10.0, std::max(sc.start_load.z(), sc.goal_load.z()) + sc.cable.length + 5.0);
}

SafetyModel::SafetyModel(const Scenario& sc, const PlannerSettings& s, const ThrustAxis* axis)
    : method_(s.minkowski),
      r_vehicle_(sc.vehicle.radius),
      h_vehicle_(0.5 * sc.vehicle.height),
      r_cable_(sc.cable.radius),
      half_cable_(0.5 * sc.cable.length),
      r_load_(sc.load.radius),
      floor_(sc.world.floor_z()),
      f_min_(sc.vehicle.thrust_min),
      f_max_(thrust_command_limit(sc, sc.vehicle.thrust_max)),
      tilt_input_(tilt_setpoint_limit(sc)) {
  // The attitude settles at (-b/a) times its setpoint, so the setpoint bound is scaled by -a/b.
  axis_ = axis ? axis : &kFirstOrderAxis;
  m_vehicle_ = sc.vehicle.mass;
  m_load_ = sc.load.mass;
  m_total_ = sc.vehicle.mass + sc.load.mass;
  tension_min_ = s.min_tension_ratio * sc.load.mass * sc.gravity;
  cable_length_ = sc.cable.length;
  gravity_ = sc.gravity;
  double z_lo = 0.0, z_hi = 0.0;
  flight_slab(sc, z_lo, z_hi);
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    geometry::Ellipsoid e = geometry::enclosing_ellipsoid(sc.obstacles[i], z_lo, z_hi);
    if (s.margin > 0.0) {
      Eigen::SelfAdjointEigenSolver<Mat3> es(e.shape);
      Vec3 ax = es.eigenvalues().cwiseSqrt().array() + s.margin;
      e.shape = es.eigenvectors() * ax.cwiseAbs2().asDiagonal() * es.eigenvectors().transpose();
    }
    ObstacleEllipsoid oe{e, static_cast<int>(i)};
    Eigen::SelfAdjointEigenSolver<Mat3> es(e.shape);
    oe.axes = es.eigenvectors();
    oe.eig = es.eigenvalues();
    oe.sqrt_eig_max = std::sqrt(oe.eig.maxCoeff());
    oe.eig_min = oe.eig.minCoeff();
    const double rs[3] = {r_vehicle_, r_cable_, r_load_}, hs[3] = {h_vehicle_, half_cable_, r_load_};
    for (int b = 0; b < 3; ++b) {
      s_max_[b] = std::max(rs[b], hs[b]);
      s_min_[b] = std::min(rs[b], hs[b]);
      oe.rho_tr[b] = std::sqrt(e.shape.trace() / (2 * rs[b] * rs[b] + hs[b] * hs[b]));
    }
    set_global_bound(oe);
    obstacles_.push_back(oe);
  }
  if (!(f_max_ > f_min_)) {  // parser fills defaults; keep the model usable when built by hand
    f_min_ = 0.0;
    f_max_ = 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  }
  // The planner accepts violations up to constraint_tol; the thrust range and the tilt bound are
  // tightened by that much so that an accepted plan keeps the true limits (the dense check's).
  {
    const double back_off = s.constraint_tol * 0.5 * (f_min_ + f_max_);
    if (f_max_ - f_min_ > 4.0 * back_off) {
      f_min_ += back_off;
      f_max_ -= back_off;
    }
    if (tilt_input_ > 2.0 * s.constraint_tol) tilt_input_ -= s.constraint_tol;
  }
  near_active_ = s.near_active;
  if (obstacles_.size() > static_cast<std::size_t>(std::max(0, s.stage_culling_from))) set_stage_culling(true);
}

namespace {
// alpha + beta o_i of the far-field bound for rho in [rho_min, rho_max] and a body spheroid of
// largest semi-axis s_max (relative margin 1e-4 for the rounding: the bound is compared with
// exact values).
Vec3 bound_denominators(const Vec3& eig, double s_max, double rho_min, double rho_max) {
  const double alpha = (1.0 + rho_max) * s_max * s_max * 1.0001, beta = (1.0 + 1.0 / rho_min) * 1.0001;
  return (alpha + beta * eig.array()).matrix();
}
}  // namespace

void SafetyModel::set_global_bound(ObstacleEllipsoid& oe) const {
  for (int b = 0; b < 3; ++b) {
    const bool dir = method_ == MinkowskiMethod::Directional;
    const double rho_min = dir ? 0.25 * oe.rho_tr[b] : oe.rho_tr[b], rho_max = dir ? 4.0 * oe.rho_tr[b] : oe.rho_tr[b];
    const Vec3 w = bound_denominators(oe.eig, s_max_[b], rho_min, rho_max);
    oe.inv_w[b] = w.cwiseInverse();
    oe.inv_sqrt_wmin[b] = 1.0 / std::sqrt(w.minCoeff());
  }
}

void SafetyModel::set_method(MinkowskiMethod m) {
  method_ = m;
  for (auto& oe : obstacles_) set_global_bound(oe);
  if (indexed_) build_index();  // the relevance radii depend on the method
}

namespace {
// The obstacles 0..n-1 in order (the full evaluation).
struct AllIds {
  int n;
  template <class F>
  void operator()(F&& f) const {
    for (int i = 0; i < n; ++i) f(i);
  }
};
// A list of them.
struct ListedIds {
  const int* ids;
  int n;
  template <class F>
  void operator()(F&& f) const {
    for (int t = 0; t < n; ++t) f(ids[t]);
  }
};
}  // namespace

void SafetyModel::state_constraints(const State& x, const model::Input* u, double* c, State* grad,
                                    model::Input* grad_u, const double* lambda, double skip_above) const {
  constraints_over(AllIds{static_cast<int>(obstacles_.size())}, x, u, c, grad, grad_u, lambda, skip_above);
}

void SafetyModel::state_constraints_of(const int* ids, int n, const State& x, const model::Input* u, double* c,
                                       State* grad, model::Input* grad_u, const double* lambda,
                                       double skip_above) const {
  constraints_over(ListedIds{ids, n}, x, u, c, grad, grad_u, lambda, skip_above);
}

template <class Ids>
void SafetyModel::constraints_over(const Ids& ids, const State& x, const model::Input* u, double* c, State* grad,
                                   model::Input* grad_u, const double* lambda, double skip_above) const {
  const Vec3 xL = x.segment<3>(Idx::xL), q = x.segment<3>(Idx::q);
  // The thrust axis (trigonometry) and the cable direction are computed on first use: far from
  // every obstacle all pairs take the far-field bound and need neither.
  bool have_nv = false, have_nc = false;
  Vec3 nv, nc;
  Eigen::Matrix<double, 3, 2> dn_dtail;
  Mat3 dn_du;
  const bool with_u = grad_u != nullptr && axis_->from_input();
  double ql = 0.0;
  auto vehicle_axis = [&]() {
    if (have_nv) return;
    axis_->axis(x, u, nv, &dn_dtail, with_u ? &dn_du : nullptr);
    have_nv = true;
  };
  auto cable_axis = [&]() {
    if (have_nc) return;
    ql = q.norm();
    nc = q / ql;
    have_nc = true;
  };
  const Vec3 pv = xL + q, pc = xL + 0.5 * q;
  ids([&](int i) {
    const int j = 3 * i;
    const ObstacleEllipsoid& ob = obstacles_[static_cast<std::size_t>(i)];
    const Vec3& po = ob.ellipsoid.center;
    const Mat3& Qo = ob.ellipsoid.shape;
    const Vec3 p[3] = {pv - po, pc - po, xL - po};
    for (int b = 0; b < 3; ++b) {
      if (lambda && lambda[j + b] == 0.0) {
        // Far-field lower bound: the global one, then the narrowed one (docs/collision.md).
        const Vec3 pt = ob.axes.transpose() * p[b];
        double lb = pt.cwiseAbs2().dot(ob.inv_w[b]) - 1.0;
        if (!(lb > skip_above) && method_ == MinkowskiMethod::Directional)
          lb = std::max(lb, far_field_sq(ob, b, pt) - 1.0);
        if (lb > skip_above) {
          c[j + b] = lb;  // a lower bound of the true value, > 0: the term is inactive
          if (grad) grad[j + b].setZero();
          if (grad_u) grad_u[j + b].setZero();
          continue;
        }
      }
      State* g = grad ? &grad[j + b] : nullptr;
      if (g) g->setZero();
      if (grad_u) grad_u[j + b].setZero();
      if (b == 0) vehicle_axis();
      else cable_axis();
      if (b == 0) {
        // Vehicle: spheroid (r_M across, h_M/2 along the thrust axis) at x_L + q.
        const auto sv = geometry::spheroid_separation(p[0], nv, r_vehicle_, h_vehicle_, Qo, method_, grad != nullptr);
        c[j] = sv.c;
        if (g) {
          g->segment<3>(Idx::xL) = sv.dc_dp;
          g->segment<3>(Idx::q) = sv.dc_dp;
          (*g)(model::kNx - 2) = sv.dc_dn.dot(dn_dtail.col(0));
          (*g)(model::kNx - 1) = sv.dc_dn.dot(dn_dtail.col(1));
          if (with_u) grad_u[j] = dn_du.transpose() * sv.dc_dn;
        }
      } else if (b == 1) {
        // Cable: spheroid (r_C across, l/2 along the cable) at x_L + q/2.
        const auto sc = geometry::spheroid_separation(p[1], nc, r_cable_, half_cable_, Qo, method_, grad != nullptr);
        c[j + 1] = sc.c;
        if (g) {
          g->segment<3>(Idx::xL) = sc.dc_dp;
          // d nc / dq = (I - nc nc') / |q|
          g->segment<3>(Idx::q) = 0.5 * sc.dc_dp + (sc.dc_dn - nc * nc.dot(sc.dc_dn)) / ql;
        }
      } else {
        // Load: sphere r_L at x_L.
        const auto sl = geometry::spheroid_separation(p[2], nc, r_load_, r_load_, Qo, method_, grad != nullptr);
        c[j + 2] = sl.c;
        if (g) g->segment<3>(Idx::xL) = sl.dc_dp;
      }
    }
  });
  // Floor: load sphere and vehicle ellipsoid above the floor.
  const int j = 3 * static_cast<int>(obstacles_.size());
  c[j] = xL.z() - r_load_ - floor_;
  c[j + 1] = pv.z() - h_vehicle_ - floor_;
  if (grad_u) {
    grad_u[j].setZero();
    grad_u[j + 1].setZero();
  }
  if (grad) {
    grad[j].setZero();
    grad[j](Idx::xL + 2) = 1.0;
    grad[j + 1].setZero();
    grad[j + 1](Idx::xL + 2) = 1.0;
    grad[j + 1](Idx::q + 2) = 1.0;
  }
}

double thrust_for_tension(const model::State& x, double t_min, double mass_vehicle, double mass_load) {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double l = q.norm(), wq = w.dot(q);
  const double nq = model::thrust_direction(x(Idx::roll), x(Idx::pitch)).dot(q) / l;
  if (!(nq > 1e-6)) return -std::numeric_limits<double>::infinity();
  const double k = mass_load / (mass_vehicle + mass_load);
  return (t_min / k - mass_vehicle * (l * w.squaredNorm() - wq * wq / l)) / nq;
}

double SafetyModel::tension(const model::State& x, const model::Input& u) const {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double l = q.norm(), wq = w.dot(q);
  const Vec3 n = model::thrust_direction(x(Idx::roll), x(Idx::pitch));
  return m_load_ / m_total_ * (u(0) * n.dot(q) / l + m_vehicle_ * (l * w.squaredNorm() - wq * wq / l));
}

double SafetyModel::tension_constraint(const model::State& x, const model::Input& u, model::State* gx,
                                       model::Input* gu) const {
  const double s = 1.0 / (m_load_ * gravity_);
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double l = q.norm(), wq = w.dot(q), f = u(0);
  const double r = x(Idx::roll), p = x(Idx::pitch);
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p);
  const Vec3 n(sp * cr, -sr, cp * cr);
  const Vec3 qh = q / l;
  const double k = m_load_ / m_total_;
  const double T = k * (f * n.dot(qh) + m_vehicle_ * (l * w.squaredNorm() - wq * wq / l));
  if (gx) {
    gx->setZero();
    const Vec3 dq = f * (n - n.dot(qh) * qh) / l +
                    m_vehicle_ * (w.squaredNorm() * qh - 2.0 * wq * w / l + wq * wq * qh / (l * l));
    const Vec3 dw = m_vehicle_ * (2.0 * l * w - 2.0 * wq * qh);
    gx->segment<3>(Idx::q) = k * s * dq;
    gx->segment<3>(Idx::w) = k * s * dw;
    const Vec3 dn_r(-sp * sr, -cr, -cp * sr), dn_p(cp * cr, 0.0, -sp * cr);
    (*gx)(Idx::roll) = k * s * f * dn_r.dot(qh);
    (*gx)(Idx::pitch) = k * s * f * dn_p.dot(qh);
  }
  if (gu) *gu = model::Input(k * s * n.dot(qh), 0.0, 0.0);
  return (T - tension_min_) * s;
}

void SafetyModel::input_constraints(const model::Input& u, double* c, model::Input* grad) const {
  const double f = u(0);
  // Scaled by the hover thrust so that all constraints are O(1).
  const double s = 1.0 / (0.5 * (f_min_ + f_max_));
  c[0] = (f - f_min_) * s;
  c[1] = (f_max_ - f) * s;
  // Tilt: roll^2 + pitch^2 <= tilt^2. The true tilt acos(cos r cos p) is never larger (spherical
  // Pythagoras), and unlike cos r cos p >= cos(tilt) this has no aliases at r, p = +-pi.
  // Written (t^2 - r^2 - p^2) / (2 t), which is t - |angle| [rad] near the bound, so that the
  // planner's constraint tolerance reads as an angle.
  const double t = tilt_input_;
  c[2] = (t * t - u(1) * u(1) - u(2) * u(2)) / (2.0 * t);
  if (grad) {
    grad[0] = model::Input(s, 0, 0);
    grad[1] = model::Input(-s, 0, 0);
    grad[2] = model::Input(0, -u(1) / t, -u(2) / t);
  }
}

namespace {
// sin(t - angle(v)) for the cone angle(v, e3) <= t, = (sin t v_z - cos t |v_xy|) / |v|, and its
// gradient with respect to v (g != nullptr).
double tilt_cone(const Vec3& v, double t, Vec3* g) {
  const double r = std::hypot(v.x(), v.y()), n = v.norm();
  if (!(n > 1e-9)) {
    if (g) g->setZero();
    return std::sin(t);
  }
  const double st = std::sin(t), ct = std::cos(t);
  const double c = (st * v.z() - ct * r) / n;
  if (g) {
    const Vec3 dr = r > 1e-12 ? Vec3(v.x() / r, v.y() / r, 0.0) : Vec3::Zero();
    *g = (Vec3(0, 0, st) - ct * dr) / n - c * v / (n * n);
  }
  return c;
}
}  // namespace

double SafetyModel::tension_of_force(const State& x, const Vec3& F) const {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double l = q.norm(), wq = w.dot(q);
  return m_load_ / m_total_ * (F.dot(q) / l + m_vehicle_ * (l * w.squaredNorm() - wq * wq / l));
}

void SafetyModel::time_delay_stage(const State& x, const model::Input& u, double* c, State* gx,
                                   model::Input* gu) const {
  using model::TdIdx;
  const Vec3 F = model::SlungTimeDelay::force(x, u);
  const double s = 1.0 / (0.5 * (f_min_ + f_max_));
  const double t = tilt_input_;
  // dF/d(x_Fx, x_Fy) = 2 [e1 e2], dF/du = diag(-1, -1, 1): chain a gradient g_F into x and u.
  auto chain = [&](int j, const Vec3& gF) {
    gx[j].setZero();
    gx[j](TdIdx::Fx) = 2.0 * gF.x();
    gx[j](TdIdx::Fy) = 2.0 * gF.y();
    gu[j] = model::Input(-gF.x(), -gF.y(), gF.z());
  };
  const bool grad = gx != nullptr && gu != nullptr;
  c[0] = (u.z() - f_min_) * s;
  const double un = u.norm(), Fn = F.norm();
  c[1] = (f_max_ - un) * s;
  Vec3 g2, g4;
  c[2] = tilt_cone(u, t, grad ? &g2 : nullptr);
  c[3] = (f_max_ - Fn) * s;
  c[4] = tilt_cone(F, t, grad ? &g4 : nullptr);
  // Minimum tension with the delivered force.
  const double sT = 1.0 / (m_load_ * gravity_);
  c[5] = (tension_of_force(x, F) - tension_min_) * sT;
  if (!grad) return;
  gx[0].setZero();
  gu[0] = model::Input(0.0, 0.0, s);
  gx[1].setZero();
  gu[1] = un > 1e-12 ? model::Input(-s * u / un) : model::Input::Zero();
  gx[2].setZero();
  gu[2] = g2;
  chain(3, Fn > 1e-12 ? Vec3(-s * F / Fn) : Vec3::Zero());
  chain(4, g4);
  {
    const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
    const double l = q.norm(), wq = w.dot(q);
    const Vec3 qh = q / l;
    const double k = m_load_ / m_total_;
    chain(5, k * sT * qh);  // dT/dF = k q^
    const Vec3 dq = (F - F.dot(qh) * qh) / l +
                    m_vehicle_ * (w.squaredNorm() * qh - 2.0 * wq * w / l + wq * wq * qh / (l * l));
    const Vec3 dw = m_vehicle_ * (2.0 * l * w - 2.0 * wq * qh);
    gx[5].segment<3>(Idx::q) = k * sT * dq;
    gx[5].segment<3>(Idx::w) = k * sT * dw;
  }
}

}  // namespace slung::plan

namespace slung::plan {

void SafetyModel::directional_range(const ObstacleEllipsoid& ob, int b, double t_lo, double t_hi, double& rho_min,
                                    double& rho_max) const {
  // rho = clamp(sqrt(p'Qo p / p'Q1 p), rho_tr/4, 4 rho_tr) (geometry/minkowski.cpp) with
  // s_min^2 |p|^2 <= p'Q1 p <= s_max^2 |p|^2 for every body axis, and t = ||p||_Qo / |p| in
  // [t_lo, t_hi]; t_lo <= 0: nothing known, the whole range (which holds minkowski.cpp's fallback
  // rho_tr for tiny p'Q1 p or p'Qo p).
  const double lo = 0.25 * ob.rho_tr[b], hi = 4.0 * ob.rho_tr[b];
  rho_min = t_lo > 0.0 ? std::clamp(t_lo / s_max_[b], lo, hi) : lo;
  rho_max = t_lo > 0.0 ? std::clamp(t_hi / s_min_[b], lo, hi) : hi;
}

double SafetyModel::far_field_sq(const ObstacleEllipsoid& ob, int b, const Vec3& pt) const {
  // far_field() at reach 0 without its square roots but one (t).
  const double p2 = pt.squaredNorm(), q2 = pt.cwiseAbs2().dot(ob.eig);
  const double t = s_min_[b] * s_min_[b] * p2 > 1e-12 && q2 > 1e-12 ? std::sqrt(q2 / p2) : 0.0;
  double rho_min, rho_max;
  directional_range(ob, b, t, t, rho_min, rho_max);
  return pt.cwiseAbs2().dot(bound_denominators(ob.eig, s_max_[b], rho_min, rho_max).cwiseInverse());
}

double SafetyModel::far_field(const ObstacleEllipsoid& ob, int b, const Vec3& pt, double reach) const {
  // Over the ball: |p'| within |p| -+ reach, ||p'||_Qo within ||p||_Qo -+ reach sqrt(o_max).
  const double pn = pt.norm(), qn = std::sqrt(pt.cwiseAbs2().dot(ob.eig));
  const double pn_lo = pn - reach, qn_lo = qn - reach * ob.sqrt_eig_max;
  const bool known = s_min_[b] * pn_lo > 1e-6 && qn_lo > 1e-6;
  double rho_min, rho_max;
  directional_range(ob, b, known ? qn_lo / (pn + reach) : 0.0, known ? (qn + reach * ob.sqrt_eig_max) / pn_lo : 0.0,
                    rho_min, rho_max);
  const Vec3 w = bound_denominators(ob.eig, s_max_[b], rho_min, rho_max);
  // ||p'||_W^-1 >= ||p||_W^-1 - reach / sqrt(min_i w_i) for every p' within reach of p.
  return std::sqrt(pt.cwiseAbs2().dot(w.cwiseInverse())) - reach / std::sqrt(w.minCoeff());
}

void SafetyModel::motion_bounds(const State& x, double f, double T, double D[3], double& floor_lb) const {
  const Vec3 xL = x.segment<3>(Idx::xL), q = x.segment<3>(Idx::q), vL = x.segment<3>(Idx::vL);
  const Vec3 w = x.segment<3>(Idx::w);
  const double l = cable_length_;
  // |q| is constant along the flow (q' = w x q), and equals l only for a consistent state, so it
  // is used as is: |w'| <= |q| f / (m_M l^2); |q''| <= |q| |w'| + |w|^2 |q|;
  // |a_L| <= (f + m_M |q''|) / m + g.
  const double ql = q.norm();
  const double wdot = ql * f / (m_vehicle_ * l * l);
  const double wmax = w.norm() + wdot * T;
  const double qdd = ql * wdot + wmax * wmax * ql;
  const double aL = (f + m_vehicle_ * qdd) / m_total_ + gravity_;
  const double aV = aL + qdd;
  const Vec3 vV = vL + w.cross(q);
  const double DL = 1.5 * (vL.norm() * T + 0.5 * aL * T * T);
  const double DV = 1.5 * (vV.norm() * T + 0.5 * aV * T * T);
  D[0] = DV;
  D[1] = std::max(DL, DV);
  D[2] = DL;
  const Vec3 pv = xL + q;
  // Floor: load sphere and vehicle ellipsoid stay above it.
  floor_lb = std::min(xL.z() - r_load_ - floor_ - DL, pv.z() - h_vehicle_ - floor_ - DV);
}

bool SafetyModel::pair_clear(const ObstacleEllipsoid& ob, const State& x, const double D[3], double& lo) const {
  const Vec3 xL = x.segment<3>(Idx::xL), q = x.segment<3>(Idx::q);
  const Vec3 pv = xL + q, pc = xL + 0.5 * q;
  const Vec3 p[3] = {pv - ob.ellipsoid.center, pc - ob.ellipsoid.center, xL - ob.ellipsoid.center};
  for (int b = 0; b < 3; ++b) {
    const Vec3 pt = ob.axes.transpose() * p[b];
    double r = std::sqrt(pt.cwiseAbs2().dot(ob.inv_w[b])) - D[b] * ob.inv_sqrt_wmin[b];
    if (!(r > 1.0) && method_ == MinkowskiMethod::Directional) r = std::max(r, far_field(ob, b, pt, D[b]));
    if (!(r > 1.0)) return false;
    lo = std::min(lo, r * r - 1.0);
  }
  return true;
}

bool SafetyModel::certified_clear_thrust(const State& x, double f, double T, double& c_lower) const {
  double D[3], fl;
  motion_bounds(x, f, T, D, fl);
  double lo = 1e300;
  for (const auto& ob : obstacles_)
    if (!pair_clear(ob, x, D, lo)) return false;
  if (fl <= 0.0) return false;
  c_lower = std::min(lo, fl);
  return true;
}

// ---- culling per stage ----------------------------------------------------------------------------

void relevance_distances(const double rs[3], const double hs[3], MinkowskiMethod method, double near_active,
                         double o_min, double o_max, double tr_min, double tr_max, double g[3]) {
  const bool dir = method == MinkowskiMethod::Directional;
  for (int b = 0; b < 3; ++b) {
    const double s_max = std::max(rs[b], hs[b]), s_min = std::min(rs[b], hs[b]);
    const double tr1 = 2.0 * rs[b] * rs[b] + hs[b] * hs[b];
    // rho_tr = sqrt(tr Qo / tr Q1) lies in [A, B]; the planner clamps rho to [rho_tr/4, 4 rho_tr]
    // (directional, narrowed from p to [t / s_max, t / s_min] with t^2 in [o_min, o_max]) or uses
    // rho_tr itself (trace_min). clamp(x, lo, hi) >= max(lo, min(x, hi)) and <= min(hi, max(x, lo)).
    const double A = std::sqrt(tr_min / tr1), B = std::sqrt(tr_max / tr1);
    double rho_lo = A, rho_hi = B;
    if (dir) {
      rho_lo = std::max(0.25 * A, std::min(std::sqrt(o_min) / s_max, 4.0 * A));
      rho_hi = std::min(4.0 * B, std::max(std::sqrt(o_max) / s_min, 0.25 * B));
    }
    // Far-field bound (bound_denominators): c >= |p|^2 / max_i(alpha + beta o_i) - 1.
    const double w_max = ((1.0 + rho_hi) * s_max * s_max * 1.0001 + (1.0 + 1.0 / rho_lo) * 1.0001 * o_max);
    g[b] = std::sqrt(w_max * (1.0 + near_active));
  }
}

namespace {
// Relative and absolute slack of the query radii (rounding of the bounds they come from).
constexpr double kRel = 1e-6, kAbs = 1e-9;
}  // namespace

void SafetyModel::set_stage_culling(bool on) {
  cull_ = on;
  if (on && !indexed_) build_index();
}

void SafetyModel::build_index() {
  indexed_ = true;
  const std::size_t n = obstacles_.size();
  const double rs[3] = {r_vehicle_, r_cable_, r_load_}, hs[3] = {h_vehicle_, half_cable_, r_load_};
  g_vl_.assign(n, 0.0);
  g_c_.assign(n, 0.0);
  cert_a_.assign(n, 0.0);
  cert_b_.assign(n, 0.0);
  std::vector<std::vector<int>> by_class;
  for (std::size_t i = 0; i < n; ++i) {
    const ObstacleEllipsoid& ob = obstacles_[i];
    const Vec3 o = ob.eig.cwiseMax(0.0);
    double g[3];
    relevance_distances(rs, hs, method_, near_active_, o.minCoeff(), o.maxCoeff(), o.sum(), o.sum(), g);
    g_vl_[i] = std::max(g[0], g[2]);
    g_c_[i] = g[1];
    // certified_clear_thrust's first test r = ||V'p||_{W^-1} - D / sqrt(w_min) > 1 holds when
    // |p| > sqrt(w_max) (1 + D / sqrt(w_min)), with W the global bound's denominators.
    for (int b = 0; b < 3; ++b) {
      const double sw_max = 1.0 / std::sqrt(ob.inv_w[b].minCoeff());
      cert_a_[i] = std::max(cert_a_[i], sw_max);
      cert_b_[i] = std::max(cert_b_[i], sw_max * ob.inv_sqrt_wmin[b]);
    }
    const double reach = std::max(g_vl_[i] + half_cable_, g_c_[i]);
    const int c = std::max(0, static_cast<int>(std::ceil(std::log2(std::max(reach, 1e-3) / 0.5))));
    if (static_cast<int>(by_class.size()) <= c) by_class.resize(static_cast<std::size_t>(c) + 1);
    by_class[static_cast<std::size_t>(c)].push_back(static_cast<int>(i));
  }
  classes_.clear();
  for (auto& ids : by_class) {
    if (ids.empty()) continue;
    CullClass cl;
    std::vector<Vec3> centres;
    for (int i : ids) {
      const auto k = static_cast<std::size_t>(i);
      cl.g_vl = std::max(cl.g_vl, g_vl_[k]);
      cl.g_c = std::max(cl.g_c, g_c_[k]);
      cl.a = std::max(cl.a, cert_a_[k]);
      cl.b = std::max(cl.b, cert_b_[k]);
      centres.push_back(obstacles_[k].ellipsoid.center);
    }
    cl.ids = std::move(ids);
    cl.tree = geometry::PointTree(std::move(centres));
    classes_.push_back(std::move(cl));
  }
}

int SafetyModel::near_obstacles(const State& x, int* ids, double scale) const {
  SLUNG_ASSERT(indexed_);
  const Vec3 q = x.segment<3>(Idx::q), mid = x.segment<3>(Idx::xL) + 0.5 * q;
  // The vehicle's and the load's centres lie |q|/2 from the midpoint, the cable's on it.
  const double half = 0.5 * q.norm();
  auto reach = [&](double g_vl, double g_c) { return scale * ((std::max(g_vl + half, g_c)) * (1.0 + kRel) + kAbs); };
  int n = 0;
  for (const CullClass& cl : classes_) {
    const double r = reach(cl.g_vl, cl.g_c);
    cl.tree.within(mid, r, [&](int k) {
      const int i = cl.ids[static_cast<std::size_t>(k)];
      const auto u = static_cast<std::size_t>(i);
      if ((obstacles_[u].ellipsoid.center - mid).norm() <= reach(g_vl_[u], g_c_[u])) ids[n++] = i;
    });
  }
  return n;
}

bool SafetyModel::certified_clear_near(const State& x, double f, double T, double& c_lower, int* ids,
                                       double scale) const {
  SLUNG_ASSERT(indexed_);
  double D[3], fl;
  motion_bounds(x, f, T, D, fl);
  const double d = std::max({D[0], D[1], D[2]});
  const Vec3 q = x.segment<3>(Idx::q), mid = x.segment<3>(Idx::xL) + 0.5 * q;
  const double half = 0.5 * q.norm();
  auto reach = [&](double a, double b) { return scale * (half + (a + d * b) * (1.0 + kRel) + kAbs); };
  int n = 0;
  for (const CullClass& cl : classes_) {
    cl.tree.within(mid, reach(cl.a, cl.b), [&](int k) {
      const int i = cl.ids[static_cast<std::size_t>(k)];
      const auto u = static_cast<std::size_t>(i);
      if ((obstacles_[u].ellipsoid.center - mid).norm() <= reach(cert_a_[u], cert_b_[u])) ids[n++] = i;
    });
  }
  double lo = 1e300;
  for (int t = 0; t < n; ++t)
    if (!pair_clear(obstacles_[static_cast<std::size_t>(ids[t])], x, D, lo)) return false;
  if (fl <= 0.0) return false;
  c_lower = std::min(lo, fl);
  return true;
}

}  // namespace slung::plan
