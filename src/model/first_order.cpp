// First-order slung-load model, derivation in docs/model.md.
#include "slung/model/first_order.hpp"

#include <algorithm>
#include <cmath>

namespace slung::model {
namespace {

inline Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace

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

State SlungFirstOrder::rest_state(const Vec3& load_position) const {
  State x = State::Zero();
  x.segment<3>(Idx::xL) = load_position;
  x(Idx::q + 2) = p_.cable_length;
  return x;
}

Vec3 SlungFirstOrder::vehicle_velocity(const State& x) {
  const Vec3 w = x.segment<3>(Idx::w), q = x.segment<3>(Idx::q);
  return x.segment<3>(Idx::vL) + w.cross(q);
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

void SlungFirstOrder::dynamics_jacobians(const State& x, const Input& u, State& xdot, StateMatrix& A,
                                         InputMatrix& B) const {
  const Vec3 q = x.segment<3>(Idx::q), w = x.segment<3>(Idx::w);
  const double roll = x(Idx::roll), pitch = x(Idx::pitch), f = u(UIdx::f);
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  const Vec3 n(sp * cr, -sr, cp * cr);
  const Vec3 dn_droll(-sp * sr, -cr, -cp * sr);
  const Vec3 dn_dpitch(cp * cr, 0.0, -sp * cr);
  const Vec3 F = f * n;
  const double mM = p_.mass_vehicle, m = p_.mass_vehicle + p_.mass_load;
  const double inv_ml2 = 1.0 / (mM * p_.cable_length * p_.cable_length);
  const Vec3 wdot = q.cross(F) * inv_ml2;
  const Vec3 wxq = w.cross(q);
  const Vec3 qdd = wdot.cross(q) + w.cross(wxq);

  xdot.segment<3>(Idx::xL) = x.segment<3>(Idx::vL);
  xdot.segment<3>(Idx::q) = wxq;
  xdot.segment<3>(Idx::vL) = (F - mM * qdd) / m - Vec3(0, 0, p_.gravity);
  xdot.segment<3>(Idx::w) = wdot;
  xdot(Idx::roll) = p_.a * roll + p_.b * u(UIdx::roll);
  xdot(Idx::pitch) = p_.a * pitch + p_.b * u(UIdx::pitch);

  const Mat3 Sq = skew(q), Sw = skew(w);
  // Partial derivatives of wdot.
  const Mat3 dwdot_dq = -skew(F) * inv_ml2;
  const Mat3 dwdot_dF = Sq * inv_ml2;
  // qdd = -[q]x wdot + w x (w x q)
  const Mat3 dqdd_dq = skew(wdot) - Sq * dwdot_dq + Sw * Sw;
  const Mat3 dqdd_dw = w.dot(q) * Mat3::Identity() + w * q.transpose() - 2.0 * q * w.transpose();
  const Mat3 dqdd_dF = -Sq * dwdot_dF;
  const Mat3 dvdot_dF = (Mat3::Identity() - mM * dqdd_dF) / m;

  A.setZero();
  A.block<3, 3>(Idx::xL, Idx::vL).setIdentity();
  A.block<3, 3>(Idx::q, Idx::q) = Sw;
  A.block<3, 3>(Idx::q, Idx::w) = -Sq;
  A.block<3, 3>(Idx::vL, Idx::q) = -mM * dqdd_dq / m;
  A.block<3, 3>(Idx::vL, Idx::w) = -mM * dqdd_dw / m;
  A.block<3, 1>(Idx::vL, Idx::roll) = dvdot_dF * (f * dn_droll);
  A.block<3, 1>(Idx::vL, Idx::pitch) = dvdot_dF * (f * dn_dpitch);
  A.block<3, 3>(Idx::w, Idx::q) = dwdot_dq;
  A.block<3, 1>(Idx::w, Idx::roll) = dwdot_dF * (f * dn_droll);
  A.block<3, 1>(Idx::w, Idx::pitch) = dwdot_dF * (f * dn_dpitch);
  A(Idx::roll, Idx::roll) = p_.a;
  A(Idx::pitch, Idx::pitch) = p_.a;

  B.setZero();
  B.block<3, 1>(Idx::vL, UIdx::f) = dvdot_dF * n;
  B.block<3, 1>(Idx::w, UIdx::f) = dwdot_dF * n;
  B(Idx::roll, UIdx::roll) = p_.b;
  B(Idx::pitch, UIdx::pitch) = p_.b;
}

void SlungFirstOrder::step(const State& x, const Input& u, double h, State& next) const {
  State k1, k2, k3, k4;
  dynamics(x, u, k1);
  dynamics(x + 0.5 * h * k1, u, k2);
  dynamics(x + 0.5 * h * k2, u, k3);
  dynamics(x + h * k3, u, k4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

namespace {
// R = A M for a continuous-time Jacobian A with the sparsity of dynamics_jacobians():
//   rows x_L: [0 0 I 0 0 0], rows q: [0 Sw 0 -Sq 0 0], rows v_L: [0 * 0 * * *], rows w: [0 * 0 0 * *],
//   roll~, pitch~: a on the diagonal.
// About 1/3 of the multiplications of the dense 14 x 14 product.
template <int C>
void apply_jacobian(const StateMatrix& A, const Eigen::Matrix<double, kNx, C>& M, Eigen::Matrix<double, kNx, C>& R) {
  R.template middleRows<3>(Idx::xL) = M.template middleRows<3>(Idx::vL);
  R.template middleRows<3>(Idx::q).noalias() =
      A.template block<3, 3>(Idx::q, Idx::q).lazyProduct(M.template middleRows<3>(Idx::q));
  R.template middleRows<3>(Idx::q).noalias() +=
      A.template block<3, 3>(Idx::q, Idx::w).lazyProduct(M.template middleRows<3>(Idx::w));
  R.template middleRows<3>(Idx::vL).noalias() =
      A.template block<3, 3>(Idx::vL, Idx::q).lazyProduct(M.template middleRows<3>(Idx::q));
  R.template middleRows<3>(Idx::vL).noalias() +=
      A.template block<3, 3>(Idx::vL, Idx::w).lazyProduct(M.template middleRows<3>(Idx::w));
  R.template middleRows<3>(Idx::vL).noalias() +=
      A.template block<3, 2>(Idx::vL, Idx::roll).lazyProduct(M.template middleRows<2>(Idx::roll));
  R.template middleRows<3>(Idx::w).noalias() =
      A.template block<3, 3>(Idx::w, Idx::q).lazyProduct(M.template middleRows<3>(Idx::q));
  R.template middleRows<3>(Idx::w).noalias() +=
      A.template block<3, 2>(Idx::w, Idx::roll).lazyProduct(M.template middleRows<2>(Idx::roll));
  R.row(Idx::roll) = A(Idx::roll, Idx::roll) * M.row(Idx::roll);
  R.row(Idx::pitch) = A(Idx::pitch, Idx::pitch) * M.row(Idx::pitch);
}
}  // namespace

// Exact Jacobians of the RK4 map (chain rule through the four stages, u held constant).
// The products with the stage Jacobians use their sparsity (apply_jacobian).
void SlungFirstOrder::step_jacobians(const State& x, const Input& u, double h, State& next, StateMatrix& Ad,
                                     InputMatrix& Bd) const {
  State k1, k2, k3, k4;
  StateMatrix A1, A2, A3, A4;
  InputMatrix B1, B2, B3, B4;
  dynamics_jacobians(x, u, k1, A1, B1);
  dynamics_jacobians(x + 0.5 * h * k1, u, k2, A2, B2);
  dynamics_jacobians(x + 0.5 * h * k2, u, k3, A3, B3);
  dynamics_jacobians(x + h * k3, u, k4, A4, B4);
  next = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  // dk_i/dx = A_i (I + c dk_{i-1}/dx) = A_i + c A_i dk_{i-1}/dx, dk_i/du = B_i + c A_i dk_{i-1}/du.
  // f does not depend on x_L, and d f / d v_L is the identity in the x_L rows, which A_i maps to
  // zero: so every dk_i has zero x_L columns and the v_L columns of A_i. Only the 8 columns of
  // q, w, roll~, pitch~ go through the chain (compact order q, w, roll~, pitch~).
  using Cols = Eigen::Matrix<double, kNx, 8>;
  auto gather = [](const StateMatrix& A, Cols& M) {
    M.leftCols<3>() = A.middleCols<3>(Idx::q);
    M.rightCols<5>() = A.middleCols<5>(Idx::w);
  };
  Cols a1, dk2, dk3, dk4, T;
  InputMatrix ek2, ek3, ek4, E;
  gather(A1, a1);
  gather(A2, dk2);
  apply_jacobian<8>(A2, a1, T);
  dk2 += (0.5 * h) * T;
  apply_jacobian<kNu>(A2, B1, E);
  ek2 = B2 + (0.5 * h) * E;
  gather(A3, dk3);
  apply_jacobian<8>(A3, dk2, T);
  dk3 += (0.5 * h) * T;
  apply_jacobian<kNu>(A3, ek2, E);
  ek3 = B3 + (0.5 * h) * E;
  gather(A4, dk4);
  apply_jacobian<8>(A4, dk3, T);
  dk4 += h * T;
  apply_jacobian<kNu>(A4, ek3, E);
  ek4 = B4 + h * E;
  T = (h / 6.0) * (a1 + 2.0 * dk2 + 2.0 * dk3 + dk4);
  Ad.setIdentity();
  Ad.block<3, 3>(Idx::xL, Idx::vL).diagonal().setConstant(h);
  Ad.middleCols<3>(Idx::q) += T.leftCols<3>();
  Ad.middleCols<5>(Idx::w) += T.rightCols<5>();
  Bd = (h / 6.0) * (B1 + 2.0 * ek2 + 2.0 * ek3 + ek4);
}

double SlungFirstOrder::tension(const State& x, const Input& u) const {
  State xdot;
  dynamics(x, u, xdot);
  const Vec3 q = x.segment<3>(Idx::q);
  const Vec3 acc = xdot.segment<3>(Idx::vL) + Vec3(0, 0, p_.gravity);
  return p_.mass_load * acc.dot(q) / q.norm();
}

}  // namespace slung::model
