#pragma once
// The block of the state both planning models share, [x_L(3) q(3) v_L(3) w(3)] in entries 0..11
// (first-order: then roll~, pitch~; time-delay: then x_Fx, x_Fy), and what follows from it alone.
// docs/model.md: q = x_M - x_L, |q| = l.
#include "slung/core/types.hpp"

namespace slung::model {

/// At rest: the load at `load_position`, the cable vertical (q = l e3), everything else zero.
template <class State>
State rest_state_of(const Vec3& load_position, double cable_length) {
  State x = State::Zero();
  x.template segment<3>(0) = load_position;
  x(5) = cable_length;
  return x;
}

/// Vehicle velocity v_L + w x q. [m/s]
template <class State>
Vec3 vehicle_velocity_of(const State& x) {
  const Vec3 w = x.template segment<3>(9), q = x.template segment<3>(3);
  return x.template segment<3>(6) + w.cross(q);
}

}  // namespace slung::model
