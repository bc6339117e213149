// Unilateral spring-damper cable, see include/slung/sim/cable.hpp.
#include "slung/sim/cable.hpp"

#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::sim {

double cable_tension_signed(const CableSpring& c, const Vec3& xv, const Vec3& vv, const Vec3& xl, const Vec3& vl) {
  const Vec3 d = xv - xl;
  const double len = d.norm();
  if (len <= 0.0) return -c.stiffness * c.rest_length;
  const Vec3 u = d / len;
  const double T = c.stiffness * (len - c.rest_length) + c.damping * u.dot(vv - vl);
  return len <= c.rest_length ? std::min(T, c.stiffness * (len - c.rest_length)) : T;
}

Vec3 cable_force(const CableSpring& c, const Vec3& xv, const Vec3& vv, const Vec3& xl, const Vec3& vl, bool* taut) {
  const Vec3 d = xv - xl;
  const double len = d.norm();
  if (len <= c.rest_length || len <= 0.0) {
    if (taut) *taut = false;
    return Vec3::Zero();
  }
  const Vec3 u = d / len;
  const double T = c.stiffness * (len - c.rest_length) + c.damping * u.dot(vv - vl);
  if (taut) *taut = T > 0.0;
  return T > 0.0 ? Vec3(T * u) : Vec3::Zero();
}

CableSpring cable_from_static_stretch(double length, double tension, double reduced_mass, double static_stretch,
                                      double damping_ratio) {
  if (!(static_stretch > 0.0) || !(static_stretch < length))
    throw InvalidInput("cable", fmt::format("static stretch must be in (0, cable.length), got {}", static_stretch));
  if (!(tension > 0.0) || !std::isfinite(tension))
    throw InvalidInput("cable", fmt::format("the cable's static tension must be positive, got {}", tension));
  if (!(reduced_mass > 0.0) || !(damping_ratio >= 0.0))
    throw InvalidInput("cable", "reduced mass must be positive and damping ratio non-negative");
  CableSpring c;
  c.rest_length = length - static_stretch;
  c.stiffness = tension / static_stretch;
  c.damping = 2.0 * damping_ratio * std::sqrt(c.stiffness * reduced_mass);
  return c;
}

}  // namespace slung::sim
