// Time-delay (Pade) slung-load model, derivation in docs/model_time_delay.md.
#include "slung/model/time_delay.hpp"
#include "slung/model/slung_state.hpp"

#include "slung/solver/rk4.hpp"

#include <cmath>
#include <string>

#include "slung/core/error.hpp"

namespace slung::model {
namespace {

void require_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw InvalidInput(name, "must be positive and finite, got " + std::to_string(v));
  }
}

}  // namespace

TimeDelayParams TimeDelayParams::from(const Scenario& sc) {
  TimeDelayParams p;
  p.mass_vehicle = sc.vehicle.mass;
  p.mass_load = sc.load.mass;
  p.cable_length = sc.cable.length;
  p.gravity = sc.gravity;
  p.delay = sc.vehicle.attitude_delay;
  return p;
}

SlungTimeDelay::SlungTimeDelay(const TimeDelayParams& p) : p_(p) {
  require_positive(p.delay, "delay (gamma_h)");
  require_positive(p.mass_vehicle, "mass_vehicle");
  require_positive(p.mass_load, "mass_load");
  require_positive(p.cable_length, "cable_length");
}

Vec3 SlungTimeDelay::force(const TimeDelayState& x, const TimeDelayInput& u) {
  return {2.0 * x(TdIdx::Fx) - u(TdUIdx::Fx), 2.0 * x(TdIdx::Fy) - u(TdUIdx::Fy), u(TdUIdx::Fz)};
}

TimeDelayInput SlungTimeDelay::hover_input() const {
  return TimeDelayInput(0.0, 0.0, (p_.mass_vehicle + p_.mass_load) * p_.gravity);
}

static_assert(TdIdx::xL == 0 && TdIdx::q == 3 && TdIdx::vL == 6 && TdIdx::w == 9, "the shared layout of slung_state.hpp");

TimeDelayState SlungTimeDelay::rest_state(const Vec3& load_position) const {
  return rest_state_of<TimeDelayState>(load_position, p_.cable_length);
}

Vec3 SlungTimeDelay::vehicle_velocity(const TimeDelayState& x) { return vehicle_velocity_of(x); }

void SlungTimeDelay::thrust_axis(const TimeDelayState& x, const TimeDelayInput* u, Vec3& n,
                                 Eigen::Matrix<double, 3, 2>* dn_dtail, Mat3* dn_du) const {
  const Vec3 F = force(x, u ? *u : hover_input());
  const double f = F.norm();
  if (!(f > 1e-9)) {
    n = Vec3::UnitZ();
    if (dn_dtail) dn_dtail->setZero();
    if (dn_du) dn_du->setZero();
    return;
  }
  n = F / f;
  const Mat3 P = (Mat3::Identity() - n * n.transpose()) / f;  // dn/dF
  // dF/d(x_Fx, x_Fy) = 2 [e1 e2], dF/du = diag(-1, -1, 1).
  if (dn_dtail) *dn_dtail = 2.0 * P.leftCols<2>();
  if (dn_du) {
    *dn_du = P;
    dn_du->leftCols<2>() *= -1.0;
  }
}

TimeDelayInput SlungTimeDelay::tilted_hover(double ax, double ay) const {
  const double f = (p_.mass_vehicle + p_.mass_load) * p_.gravity;
  return TimeDelayInput(f * ax, f * ay, f);
}

// xdot = f(x, u) with F = force(x, u):  x_L' = v_L,  q' = w x q,  w' = q x F / (m_M l^2),
// v_L' = (F - m_M q'') / (m_M + m_L) - g e3 with q'' = w' x q + w x (w x q),
// x_F' = (2 / gamma_h) (F_xy,des - x_F)   (first-order Pade of e^{-gamma_h s}).
void SlungTimeDelay::dynamics(const TimeDelayState& x, const TimeDelayInput& u, TimeDelayState& xdot) const {
  const Vec3 q = x.segment<3>(TdIdx::q), w = x.segment<3>(TdIdx::w);
  const Vec3 F = force(x, u);
  const double inv_ml2 = 1.0 / (p_.mass_vehicle * p_.cable_length * p_.cable_length);
  const Vec3 wdot = q.cross(F) * inv_ml2;
  const Vec3 qdd = wdot.cross(q) + w.cross(w.cross(q));
  const double m = p_.mass_vehicle + p_.mass_load;
  const double a = 2.0 / p_.delay;
  xdot.segment<3>(TdIdx::xL) = x.segment<3>(TdIdx::vL);
  xdot.segment<3>(TdIdx::q) = w.cross(q);
  xdot.segment<3>(TdIdx::vL) = (F - p_.mass_vehicle * qdd) / m - Vec3(0, 0, p_.gravity);
  xdot.segment<3>(TdIdx::w) = wdot;
  xdot(TdIdx::Fx) = a * (u(TdUIdx::Fx) - x(TdIdx::Fx));
  xdot(TdIdx::Fy) = a * (u(TdUIdx::Fy) - x(TdIdx::Fy));
}

// Same blocks as the first-order model (docs/model.md) with the thrust vector F as the input of the
// translational part; F depends on x only through x_F (dF/dx_F = 2 [e1 e2]) and on u through
// dF/du = diag(-1, -1, 1).
void SlungTimeDelay::dynamics_jacobians(const TimeDelayState& x, const TimeDelayInput& u, TimeDelayState& xdot,
                                        TimeDelayStateMatrix& A, TimeDelayInputMatrix& B) const {
  dynamics(x, u, xdot);
  const Vec3 q = x.segment<3>(TdIdx::q), w = x.segment<3>(TdIdx::w);
  const Vec3 F = force(x, u);
  const double mM = p_.mass_vehicle, m = p_.mass_vehicle + p_.mass_load;
  const double inv_ml2 = 1.0 / (mM * p_.cable_length * p_.cable_length);
  const Vec3 wdot = q.cross(F) * inv_ml2;
  const double qF = q.dot(F), ww = w.squaredNorm(), wq = w.dot(q), qq = q.squaredNorm();
  const double cm = -mM / m;
  const double a = 2.0 / p_.delay;

  // qdd = -[q]x wdot + w x (w x q):
  //   d qdd/dq = [wdot]x + (F q' - (q.F) I) / (m_M l^2) + w w' - |w|^2 I,
  //   d qdd/dw = (w.q) I + w q' - 2 q w',  d qdd/dF = -(q q' - |q|^2 I) / (m_M l^2).
  Mat3 dqdd_dq = inv_ml2 * F * q.transpose() + w * w.transpose() + skew(wdot);
  dqdd_dq.diagonal().array() -= inv_ml2 * qF + ww;
  Mat3 dqdd_dw = w * q.transpose() - 2.0 * q * w.transpose();
  dqdd_dw.diagonal().array() += wq;
  Mat3 dqdd_dF = -inv_ml2 * q * q.transpose();
  dqdd_dF.diagonal().array() += inv_ml2 * qq;
  const Mat3 dv_dF = (Mat3::Identity() - mM * dqdd_dF) / m;
  const Mat3 dw_dF = inv_ml2 * skew(q);

  A.setZero();
  A.block<3, 3>(TdIdx::xL, TdIdx::vL).setIdentity();
  A.block<3, 3>(TdIdx::q, TdIdx::q) = skew(w);
  A.block<3, 3>(TdIdx::q, TdIdx::w) = -skew(q);
  A.block<3, 3>(TdIdx::vL, TdIdx::q) = cm * dqdd_dq;
  A.block<3, 3>(TdIdx::vL, TdIdx::w) = cm * dqdd_dw;
  A.block<3, 2>(TdIdx::vL, TdIdx::Fx) = 2.0 * dv_dF.leftCols<2>();
  A.block<3, 3>(TdIdx::w, TdIdx::q) = -inv_ml2 * skew(F);
  A.block<3, 2>(TdIdx::w, TdIdx::Fx) = 2.0 * dw_dF.leftCols<2>();
  A(TdIdx::Fx, TdIdx::Fx) = -a;
  A(TdIdx::Fy, TdIdx::Fy) = -a;

  B.setZero();
  B.block<3, 2>(TdIdx::vL, TdUIdx::Fx) = -dv_dF.leftCols<2>();
  B.block<3, 1>(TdIdx::vL, TdUIdx::Fz) = dv_dF.col(2);
  B.block<3, 2>(TdIdx::w, TdUIdx::Fx) = -dw_dF.leftCols<2>();
  B.block<3, 1>(TdIdx::w, TdUIdx::Fz) = dw_dF.col(2);
  B(TdIdx::Fx, TdUIdx::Fx) = a;
  B(TdIdx::Fy, TdUIdx::Fy) = a;
}

// RK4, its exact Jacobians and the dense inter-node output: the generic ones (solver/rk4.hpp).
void SlungTimeDelay::step(const TimeDelayState& x, const TimeDelayInput& u, double h, TimeDelayState& next) const {
  solver::rk4_step_dense(*this, x, u, h, 0, nullptr, next, nullptr);
}

void SlungTimeDelay::step_jacobians(const TimeDelayState& x, const TimeDelayInput& u, double h,
                                    TimeDelayState& next, TimeDelayStateMatrix& Ad,
                                    TimeDelayInputMatrix& Bd) const {
  solver::rk4_step_dense_jacobians(*this, x, u, h, 0, nullptr, next, Ad, Bd, nullptr, nullptr, nullptr);
}

void SlungTimeDelay::step_dense(const TimeDelayState& x, const TimeDelayInput& u, double h, int n,
                                const double* theta, TimeDelayState& next, TimeDelayState* out) const {
  solver::rk4_step_dense(*this, x, u, h, n, theta, next, out);
}

void SlungTimeDelay::step_dense_jacobians(const TimeDelayState& x, const TimeDelayInput& u, double h, int n,
                                          const double* theta, TimeDelayState& next, TimeDelayStateMatrix& Ad,
                                          TimeDelayInputMatrix& Bd, TimeDelayState* out, TimeDelayStateMatrix* Aj,
                                          TimeDelayInputMatrix* Bj) const {
  solver::rk4_step_dense_jacobians(*this, x, u, h, n, theta, next, Ad, Bd, out, Aj, Bj);
}

double SlungTimeDelay::tension(const TimeDelayState& x, const TimeDelayInput& u) const {
  TimeDelayState xdot;
  dynamics(x, u, xdot);
  const Vec3 q = x.segment<3>(TdIdx::q);
  const Vec3 acc = xdot.segment<3>(TdIdx::vL) + Vec3(0, 0, p_.gravity);
  return p_.mass_load * acc.dot(q) / q.norm();
}

}  // namespace slung::model
