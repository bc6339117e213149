#pragma once
// Unilateral spring-damper cable of the truth models (single vehicle: ElasticSlungTruthModel;
// team: team::TeamTruthModel). docs/truth_model.md.
#include "slung/core/types.hpp"

namespace slung::sim {

/// Tension on the load T = max(0, k (|d| - l0) + c d/dt|d|) d/|d|, d = x_vehicle - x_load,
/// and zero whenever |d| <= l0 (slack).
struct CableSpring {
  double rest_length = 1.0;  // [m] l0
  double stiffness = 4.5e3;  // [N/m] k
  double damping = 60.0;     // [N s/m] c
};

/// Signed spring tension k (|d| - l0) + c d/dt|d| [N] (< 0: the cable would push, i.e. it is slack;
/// also < 0 whenever |d| <= l0).
double cable_tension_signed(const CableSpring& c, const Vec3& x_vehicle, const Vec3& v_vehicle, const Vec3& x_load,
                            const Vec3& v_load);
/// Tension force on the load [N]; `taut` (optional) tells whether the cable pulls.
Vec3 cable_force(const CableSpring& c, const Vec3& x_vehicle, const Vec3& v_vehicle, const Vec3& x_load,
                 const Vec3& v_load, bool* taut = nullptr);

/// The cable of a nominal taut cable of length `length`: stiffness such that `tension` stretches it
/// by `static_stretch` (rest length length - static_stretch, so a load hanging with that tension is
/// where the taut model puts it) and damping 2 zeta sqrt(k mu) with mu the reduced mass of the two
/// bodies it joins (near-critical damping of the cable mode for zeta = 1).
CableSpring cable_from_static_stretch(double length, double tension, double reduced_mass, double static_stretch,
                                      double damping_ratio);

}  // namespace slung::sim
