#include "slung/control/geometric.hpp"

#include <algorithm>
#include <cmath>

namespace slung::control {

using model::Idx;

model::Input GeometricController::control(const model::State& x, const model::State& xr, const Vec3& acc_ref) const {
  const auto& p = m_.params();
  const double m = p.mass_vehicle + p.mass_load, l = p.cable_length;
  const Vec3 e3(0, 0, 1);
  // Load loop: desired force on the whole system -> desired cable direction (q points load -> vehicle).
  const Vec3 ex = x.segment<3>(Idx::xL) - xr.segment<3>(Idx::xL);
  const Vec3 ev = x.segment<3>(Idx::vL) - xr.segment<3>(Idx::vL);
  Vec3 A = m * (acc_ref + p.gravity * e3 - g_.kx * ex - g_.kv * ev);
  if (A.z() < 0.2 * m * p.gravity) A.z() = 0.2 * m * p.gravity;  // never command a downward pull
  const Vec3 qd = A.normalized();
  const Vec3 qh = x.segment<3>(Idx::q).normalized();
  const Vec3 w = x.segment<3>(Idx::w);
  // Cable loop on S^2: rotate q toward qd, damp w; F_perp from w' = q x F / (m_M l^2).
  const Vec3 wdot_des = g_.kq * qh.cross(qd) - g_.kw * w;
  const Vec3 F_par = (A.dot(qh) + p.mass_vehicle * l * w.squaredNorm()) * qh;
  const Vec3 F = F_par + p.mass_vehicle * l * wdot_des.cross(qh);
  model::Input u;
  u(0) = F.norm();
  double roll, pitch;
  model::roll_pitch_from_direction(F / u(0), roll, pitch);
  // Static gain of the first-order attitude response is -b/a; invert it.
  const double k = -p.a / p.b;
  u(1) = std::clamp(k * roll, -0.6, 0.6);
  u(2) = std::clamp(k * pitch, -0.6, 0.6);
  return u;
}

}  // namespace slung::control
