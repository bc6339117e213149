#pragma once
// Geometric controller for the slung-load system on the first-order model, after the structure of
// Sreenath, Lee & Kumar (CDC 2013): a load-position loop gives the desired cable direction, a
// cable-attitude loop on S^2 gives the perpendicular vehicle force. Used as the nominal controller
// of the MPC's first solve (seed Algorithm 3, line 8). Design: docs/controller.md.
#include "slung/control/reference.hpp"
#include "slung/model/first_order.hpp"

namespace slung::control {

struct GeometricGains {
  double kx = 2.0;    // [1/s^2] load position (scaled by total mass)
  double kv = 2.6;    // [1/s] load velocity
  double kq = 20.0;   // [1/s^2] cable direction
  double kw = 8.0;    // [1/s] cable angular rate
};

class GeometricController {
 public:
  GeometricController(const model::SlungFirstOrder& m, GeometricGains g = {}) : m_(m), g_(g) {}
  /// Input that tracks (xr, ur); `acc_ref` is the load's reference acceleration.
  model::Input control(const model::State& x, const model::State& xr, const Vec3& acc_ref) const;

 private:
  const model::SlungFirstOrder& m_;
  GeometricGains g_;
};

}  // namespace slung::control
