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

/// The controller on the shared state block [x_L q v_L w]; it computes the vehicle force, which a
/// planning model M turns into its input (M::input_for_force).
class GeometricController {
 public:
  /// Any planning model (its params() carry the masses, cable length and gravity).
  template <class M>
  explicit GeometricController(const M& m, GeometricGains g = {})
      : m_vehicle_(m.params().mass_vehicle), m_load_(m.params().mass_load), l_(m.params().cable_length),
        gravity_(m.params().gravity), g_(g) {}
  /// Vehicle force [N] that tracks xr; `acc_ref` is the load's reference acceleration.
  Vec3 force(const model::State& x, const model::State& xr, const Vec3& acc_ref) const;
  /// The first-order model's input for that force (model::SlungFirstOrder::input_for_force).
  model::Input control(const model::SlungFirstOrder& m, const model::State& x, const model::State& xr,
                       const Vec3& acc_ref) const {
    return m.input_for_force(force(x, xr, acc_ref));
  }

 private:
  double m_vehicle_, m_load_, l_, gravity_;
  GeometricGains g_;
};

}  // namespace slung::control
