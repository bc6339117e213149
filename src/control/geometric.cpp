#include "slung/control/geometric.hpp"

#include <algorithm>
#include <cmath>

namespace slung::control {

using model::Idx;

Vec3 GeometricController::force(const model::State& x, const model::State& xr, const Vec3& acc_ref) const {
  const double m = m_vehicle_ + m_load_, l = l_;
  const Vec3 e3(0, 0, 1);
  // Load loop: desired force on the whole system -> desired cable direction (q points load -> vehicle).
  const Vec3 ex = x.segment<3>(Idx::xL) - xr.segment<3>(Idx::xL);
  const Vec3 ev = x.segment<3>(Idx::vL) - xr.segment<3>(Idx::vL);
  Vec3 A = m * (acc_ref + gravity_ * e3 - g_.kx * ex - g_.kv * ev);
  if (A.z() < 0.2 * m * gravity_) A.z() = 0.2 * m * gravity_;  // never command a downward pull
  const Vec3 qd = A.normalized();
  const Vec3 qh = x.segment<3>(Idx::q).normalized();
  const Vec3 w = x.segment<3>(Idx::w);
  // Cable loop on S^2: rotate q toward qd, damp w; F_perp from w' = q x F / (m_M l^2).
  const Vec3 wdot_des = g_.kq * qh.cross(qd) - g_.kw * w;
  const Vec3 F_par = (A.dot(qh) + m_vehicle_ * l * w.squaredNorm()) * qh;
  return F_par + m_vehicle_ * l * wdot_des.cross(qh);
}

}  // namespace slung::control
