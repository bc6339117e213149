// First-order slung-load model, derivation in docs/model.md.
#include "slung/model/first_order.hpp"
#include "slung/model/slung_state.hpp"

#include "slung/solver/rk4.hpp"

#include <algorithm>
#include <cmath>

namespace slung::model {

FirstOrderParams FirstOrderParams::from(const Scenario& sc) {
  FirstOrderParams p;
  p.mass_vehicle = sc.vehicle.mass;
  p.mass_load = sc.load.mass;
  p.cable_length = sc.cable.length;
  p.gravity = sc.gravity;
  p.a = sc.vehicle.attitude_a;
  p.b = sc.vehicle.attitude_b;
  return p;
}

Vec3 thrust_direction(double roll, double pitch) {
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  return {sp * cr, -sr, cp * cr};
}

void roll_pitch_from_direction(const Vec3& n, double& roll, double& pitch) {
  roll = -std::asin(std::clamp(n.y(), -1.0, 1.0));
  pitch = std::atan2(n.x(), n.z());
}

SlungFirstOrder::SlungFirstOrder(const FirstOrderParams& p) : p_(p) {}

Input SlungFirstOrder::hover_input() const {
  return Input((p_.mass_vehicle + p_.mass_load) * p_.gravity, 0.0, 0.0);
}

static_assert(Idx::xL == 0 && Idx::q == 3 && Idx::vL == 6 && Idx::w == 9, "the shared layout of slung_state.hpp");

State SlungFirstOrder::rest_state(const Vec3& load_position) const {
  return rest_state_of<State>(load_position, p_.cable_length);
}

Vec3 SlungFirstOrder::vehicle_velocity(const State& x) { return vehicle_velocity_of(x); }

void SlungFirstOrder::thrust_axis(const State& x, const Input*, Vec3& n, Eigen::Matrix<double, 3, 2>* dn_dtail,
                                  Mat3* dn_du) {
  const double roll = x(Idx::roll), pitch = x(Idx::pitch);
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  n = Vec3(sp * cr, -sr, cp * cr);
  if (dn_dtail) {
    dn_dtail->col(0) = Vec3(-sp * sr, -cr, -cp * sr);
    dn_dtail->col(1) = Vec3(cp * cr, 0.0, -sp * cr);
  }
  if (dn_du) dn_du->setZero();
}

Input SlungFirstOrder::input_for_force(const Vec3& F) const {
  Input u;
  u(UIdx::f) = F.norm();
  double roll, pitch;
  roll_pitch_from_direction(F / u(UIdx::f), roll, pitch);
  // Static gain of the first-order attitude response is -b/a; invert it.
  const double k = -p_.a / p_.b;
  u(UIdx::roll) = std::clamp(k * roll, -0.6, 0.6);
  u(UIdx::pitch) = std::clamp(k * pitch, -0.6, 0.6);
  return u;
}

Input SlungFirstOrder::tilted_hover(double ax, double ay) const {
  // n ~ [pitch, -roll, 1] for small angles.
  Input u = hover_input();
  u(UIdx::pitch) = ax;
  u(UIdx::roll) = -ay;
  return u;
}

// xdot = f(x, u):  x_L' = v_L,  q' = w x q,  w' = q x F / (m_M l^2),
// v_L' = (F - m_M q'') / (m_M + m_L) - g e3 with q'' = w' x q + w x (w x q),
// roll~' = a roll~ + b roll~_des, pitch~' = a pitch~ + b pitch~_des, F = f n(roll~, pitch~).
void SlungFirstOrder::dynamics(const State& x, const Input& u, State& xdot) const {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const Vec3 F = u(UIdx::f) * thrust_direction(x(Idx::roll), x(Idx::pitch));
  const double inv_ml2 = 1.0 / (p_.mass_vehicle * p_.cable_length * p_.cable_length);
  const Vec3 wdot = q.cross(F) * inv_ml2;
  const Vec3 qdd = wdot.cross(q) + w.cross(w.cross(q));
  const double m = p_.mass_vehicle + p_.mass_load;
  xdot.segment<3>(Idx::xL) = x.segment<3>(Idx::vL);
  xdot.segment<3>(Idx::q) = w.cross(q);
  xdot.segment<3>(Idx::vL) = (F - p_.mass_vehicle * qdd) / m - Vec3(0, 0, p_.gravity);
  xdot.segment<3>(Idx::w) = wdot;
  xdot(Idx::roll) = p_.a * x(Idx::roll) + p_.b * u(UIdx::roll);
  xdot(Idx::pitch) = p_.a * x(Idx::pitch) + p_.b * u(UIdx::pitch);
}

namespace {
// The nonzero blocks of the continuous Jacobians (sparsity in dynamics_jacobians()).
struct JacobianBlocks {
  Mat3 qq, qw, vq, vw, wq;                // d q'/dq, d q'/dw, d v_L'/dq, d v_L'/dw, d w'/dq
  Eigen::Matrix<double, 3, 2> vr, wr;     // d v_L'/d(roll~, pitch~), d w'/d(roll~, pitch~)
  Vec3 vf, wf;                            // d v_L'/df, d w'/df
};
}  // namespace

// xdot and the Jacobian blocks at (x, u).
static void jacobian_blocks(const FirstOrderParams& p, const State& x, const Input& u, State& xdot, JacobianBlocks& J) {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double roll = x(Idx::roll), pitch = x(Idx::pitch), f = u(UIdx::f);
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  const Vec3 n(sp * cr, -sr, cp * cr);
  const Vec3 dn_droll(-sp * sr, -cr, -cp * sr);
  const Vec3 dn_dpitch(cp * cr, 0.0, -sp * cr);
  const Vec3 F = f * n;
  const double mM = p.mass_vehicle, m = p.mass_vehicle + p.mass_load;
  const double inv_ml2 = 1.0 / (mM * p.cable_length * p.cable_length);
  const Vec3 wdot = q.cross(F) * inv_ml2;
  const Vec3 wxq = w.cross(q);
  const Vec3 qdd = wdot.cross(q) + w.cross(wxq);

  xdot.segment<3>(Idx::xL) = x.segment<3>(Idx::vL);
  xdot.segment<3>(Idx::q) = wxq;
  xdot.segment<3>(Idx::vL) = (F - mM * qdd) / m - Vec3(0, 0, p.gravity);
  xdot.segment<3>(Idx::w) = wdot;
  xdot(Idx::roll) = p.a * roll + p.b * u(UIdx::roll);
  xdot(Idx::pitch) = p.a * pitch + p.b * u(UIdx::pitch);

  // With [a]x [b]x = b a' - (a.b) I no 3 x 3 products are needed:
  //   d wdot/dq = -[F]x / (m_M l^2),  d wdot/dF = [q]x / (m_M l^2),
  //   qdd = -[q]x wdot + w x (w x q):
  //   d qdd/dq = [wdot]x + (F q' - (q.F) I) / (m_M l^2) + w w' - |w|^2 I,
  //   d qdd/dw = (w.q) I + w q' - 2 q w',  d qdd/dF = -(q q' - |q|^2 I) / (m_M l^2),
  //   d v_L'/dF = (I - m_M d qdd/dF) / m,  d v_L'/dx = -(m_M / m) d qdd/dx otherwise.
  const double qF = q.dot(F), ww = w.squaredNorm(), wq = w.dot(q), qq = q.squaredNorm();
  const double cm = -mM / m;
  Mat3 dqdd_dq = inv_ml2 * F * q.transpose() + w * w.transpose();
  dqdd_dq.diagonal().array() -= inv_ml2 * qF + ww;
  dqdd_dq(0, 1) -= wdot.z();
  dqdd_dq(0, 2) += wdot.y();
  dqdd_dq(1, 0) += wdot.z();
  dqdd_dq(1, 2) -= wdot.x();
  dqdd_dq(2, 0) -= wdot.y();
  dqdd_dq(2, 1) += wdot.x();
  J.vq = cm * dqdd_dq;
  J.vw = cm * (w * q.transpose() - 2.0 * q * w.transpose());
  J.vw.diagonal().array() += cm * wq;
  J.qq = skew(w);
  J.qw = -skew(q);
  J.wq = -inv_ml2 * skew(F);
  // d v_L'/dF v = (v + m_M / (m_M l^2) (q (q.v) - |q|^2 v)) / m,  d wdot/dF v = q x v / (m_M l^2).
  auto dv_dF = [&](const Vec3& v) -> Vec3 { return (v + (mM * inv_ml2) * (q * q.dot(v) - qq * v)) / m; };
  auto dw_dF = [&](const Vec3& v) -> Vec3 { return inv_ml2 * q.cross(v); };
  J.vr.col(0) = dv_dF(f * dn_droll);
  J.vr.col(1) = dv_dF(f * dn_dpitch);
  J.wr.col(0) = dw_dF(f * dn_droll);
  J.wr.col(1) = dw_dF(f * dn_dpitch);
  J.vf = dv_dF(n);
  J.wf = dw_dF(n);
}

void SlungFirstOrder::dynamics_jacobians(const State& x, const Input& u, State& xdot, StateMatrix& A,
                                         InputMatrix& B) const {
  JacobianBlocks J;
  jacobian_blocks(p_, x, u, xdot, J);
  A.setZero();
  A.block<3, 3>(Idx::xL, Idx::vL).setIdentity();
  A.block<3, 3>(Idx::q, Idx::q) = J.qq;
  A.block<3, 3>(Idx::q, Idx::w) = J.qw;
  A.block<3, 3>(Idx::vL, Idx::q) = J.vq;
  A.block<3, 3>(Idx::vL, Idx::w) = J.vw;
  A.block<3, 2>(Idx::vL, Idx::roll) = J.vr;
  A.block<3, 3>(Idx::w, Idx::q) = J.wq;
  A.block<3, 2>(Idx::w, Idx::roll) = J.wr;
  A(Idx::roll, Idx::roll) = p_.a;
  A(Idx::pitch, Idx::pitch) = p_.a;

  B.setZero();
  B.block<3, 1>(Idx::vL, UIdx::f) = J.vf;
  B.block<3, 1>(Idx::w, UIdx::f) = J.wf;
  B(Idx::roll, UIdx::roll) = p_.b;
  B(Idx::pitch, UIdx::pitch) = p_.b;
}

void SlungFirstOrder::step(const State& x, const Input& u, double h, State& next) const {
  step_dense(x, u, h, 0, nullptr, next, nullptr);
}

namespace {
// The RK4 chain works on the transposes of the 8 general state columns of dk_i/dx (those of q, w,
// roll~, pitch~, rows 0-7) and of dk_i/du (rows 8-10), padded to 16 rows: the products R' = M' A'
// with a continuous Jacobian A are then 16-wide column operations (vectorized 4 or 8 wide).
// f does not depend on x_L, and d f / d v_L is the identity in the x_L rows, which every A_i maps to
// zero: so every dk_i has zero x_L columns and the v_L columns of A_i (identity in the x_L rows).
using Chain = Eigen::Matrix<double, 16, kNx>;

// J' for one stage: rows 0-7 the 8 general columns of A, rows 8-10 the columns of B.
void chain_start(const JacobianBlocks& J, double a, double b, Chain& C) {
  C.setZero();
  C.block<3, 3>(0, Idx::q) = J.qq.transpose();
  C.block<3, 3>(0, Idx::vL) = J.vq.transpose();
  C.block<3, 3>(0, Idx::w) = J.wq.transpose();
  C.block<3, 3>(3, Idx::q) = J.qw.transpose();
  C.block<3, 3>(3, Idx::vL) = J.vw.transpose();
  C.block<2, 3>(6, Idx::vL) = J.vr.transpose();
  C.block<2, 3>(6, Idx::w) = J.wr.transpose();
  C(6, Idx::roll) = a;
  C(7, Idx::pitch) = a;
  C.block<1, 3>(8, Idx::vL) = J.vf.transpose();
  C.block<1, 3>(8, Idx::w) = J.wf.transpose();
  C(9, Idx::roll) = b;
  C(10, Idx::pitch) = b;
}

// R += c M A' (R' = (A M)' for the stacked columns M of dk/dx and dk/du), by the blocks of A.
void chain_apply(const JacobianBlocks& J, double a, const Chain& M, double c, Chain& R) {
  const Mat3 qq = c * J.qq.transpose(), qw = c * J.qw.transpose(), vq = c * J.vq.transpose(),
             vw = c * J.vw.transpose(), wq = c * J.wq.transpose();
  const Eigen::Matrix<double, 2, 3> vr = c * J.vr.transpose(), wr = c * J.wr.transpose();
  R.middleCols<3>(Idx::xL) += c * M.middleCols<3>(Idx::vL);
  R.middleCols<3>(Idx::q).noalias() += M.middleCols<3>(Idx::q).lazyProduct(qq) + M.middleCols<3>(Idx::w).lazyProduct(qw);
  R.middleCols<3>(Idx::vL).noalias() += M.middleCols<3>(Idx::q).lazyProduct(vq) +
                                        M.middleCols<3>(Idx::w).lazyProduct(vw) +
                                        M.middleCols<2>(Idx::roll).lazyProduct(vr);
  R.middleCols<3>(Idx::w).noalias() += M.middleCols<3>(Idx::q).lazyProduct(wq) + M.middleCols<2>(Idx::roll).lazyProduct(wr);
  R.middleCols<2>(Idx::roll) += (c * a) * M.middleCols<2>(Idx::roll);
}
}  // namespace

void dense_weights(double theta, double b[4]) { solver::rk4_dense_weights(theta, b); }

void SlungFirstOrder::step_dense(const State& x, const Input& u, double h, int n, const double* theta, State& next,
                                 State* out) const {
  State k1, k2, k3, k4;
  dynamics(x, u, k1);
  dynamics(x + 0.5 * h * k1, u, k2);
  dynamics(x + 0.5 * h * k2, u, k3);
  dynamics(x + h * k3, u, k4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  for (int j = 0; j < n; ++j) {
    double b[4];
    dense_weights(theta[j], b);
    out[j] = x + h * (b[0] * k1 + b[1] * k2 + b[2] * k3 + b[3] * k4);
  }
}

namespace {
// Ad, Bd of x + h sum_i b_i k_i from the chain's stacked transposed columns S = h sum_i b_i dk_i'
// and sum_i b_i (= theta; 1 for the full step).
void assemble(const Eigen::Matrix<double, 16, kNx>& S, double h_theta, StateMatrix& Ad, InputMatrix& Bd) {
  Ad.setIdentity();
  Ad.block<3, 3>(Idx::xL, Idx::vL).diagonal().setConstant(h_theta);
  Ad.middleCols<3>(Idx::q) += S.topRows<3>().transpose();
  Ad.middleCols<5>(Idx::w) += S.middleRows<5>(3).transpose();
  Bd = S.middleRows<3>(8).transpose();
}
}  // namespace

// Exact Jacobians of the RK4 map (chain rule through the four stages, u held constant):
// dk_i/dx = A_i (I + c dk_{i-1}/dx) = A_i + c A_i dk_{i-1}/dx, dk_i/du = B_i + c A_i dk_{i-1}/du.
void SlungFirstOrder::step_dense_jacobians(const State& x, const Input& u, double h, int n, const double* theta,
                                           State& next, StateMatrix& Ad, InputMatrix& Bd, State* out,
                                           StateMatrix* Aj, InputMatrix* Bj) const {
  State k1, k2, k3, k4;
  JacobianBlocks J1, J2, J3, J4;
  jacobian_blocks(p_, x, u, k1, J1);
  jacobian_blocks(p_, x + 0.5 * h * k1, u, k2, J2);
  jacobian_blocks(p_, x + 0.5 * h * k2, u, k3, J3);
  jacobian_blocks(p_, x + h * k3, u, k4, J4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  Chain d1, d2, d3, d4;
  chain_start(J1, p_.a, p_.b, d1);
  chain_start(J2, p_.a, p_.b, d2);
  chain_apply(J2, p_.a, d1, 0.5 * h, d2);
  chain_start(J3, p_.a, p_.b, d3);
  chain_apply(J3, p_.a, d2, 0.5 * h, d3);
  chain_start(J4, p_.a, p_.b, d4);
  chain_apply(J4, p_.a, d3, h, d4);
  assemble((h / 6.0) * (d1 + 2.0 * d2 + 2.0 * d3 + d4), h, Ad, Bd);
  for (int j = 0; j < n; ++j) {
    double b[4];
    dense_weights(theta[j], b);
    out[j] = x + h * (b[0] * k1 + b[1] * k2 + b[2] * k3 + b[3] * k4);
    assemble(h * (b[0] * d1 + b[1] * d2 + b[2] * d3 + b[3] * d4), h * theta[j], Aj[j], Bj[j]);
  }
}

void SlungFirstOrder::step_jacobians(const State& x, const Input& u, double h, State& next, StateMatrix& Ad,
                                     InputMatrix& Bd) const {
  step_dense_jacobians(x, u, h, 0, nullptr, next, Ad, Bd, nullptr, nullptr, nullptr);
}

double SlungFirstOrder::tension(const State& x, const Input& u) const {
  State xdot;
  dynamics(x, u, xdot);
  const Vec3 q = x.segment<3>(Idx::q);
  const Vec3 acc = xdot.segment<3>(Idx::vL) + Vec3(0, 0, p_.gravity);
  return p_.mass_load * acc.dot(q) / q.norm();
}

}  // namespace slung::model
