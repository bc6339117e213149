#pragma once
// Differential flatness of n multirotors carrying a point-mass load on rigid cables, seed (3.1),
// (3.3) and Appendix A (A.1)-(A.24). Derivation, frames and signs: docs/team_flatness.md.
//
// Conventions (same as the single-vehicle model, docs/model.md):
//  * q_i is the unit vector from the load up to vehicle i:  x_i = x_L + l_i q_i.
//  * T_i = T_i q_i is the tension force cable i applies to the LOAD (it pulls the load toward
//    the vehicle); the cable pulls vehicle i with -T_i.
//      load:      m_L a_L = sum_i T_i - m_L g e3                       seed (3.1), 4th block
//      vehicle i: m_i a_i = f_i R_i e3 - m_i g e3 - T_i                 seed (3.1), 2nd line
//      attitude:  dR_i/dt = R_i hat(Omega_i),  J_i dOmega_i/dt = M_i - Omega_i x J_i Omega_i
//  * R_i maps body to world; zero yaw in the ZYX-Euler sense, R = R_y(pitch) R_x(roll):
//    z_B = F/|F|, x_B = (e2 x z_B)/|e2 x z_B|, y_B = z_B x x_B. Quaternions stored (w, x, y, z).
//  * Flat outputs: x_L and T_2..T_n (T_1 follows from the load equation, seed (A.1)).
#include <array>
#include <vector>

#include "slung/core/types.hpp"

namespace slung::flatness {

inline constexpr int kLoadDerivatives = 7;     // x_L, x_L^(1) .. x_L^(6)   (eta_L = 6)
inline constexpr int kTensionDerivatives = 5;  // T_i, T_i^(1) .. T_i^(4)   (eta_T = 4)

/// Physical parameters of the team; every vector has one entry per vehicle (n >= 2).
struct TeamFlatnessParams {
  double load_mass = 0.976;                 // [kg] m_L
  double gravity = kDefaultGravity;         // [m/s^2]
  std::vector<double> vehicle_mass;         // [kg] m_i
  std::vector<double> cable_length;         // [m] l_i
  std::vector<Mat3> inertia;                // [kg m^2] J_i (body frame)
  int count() const { return static_cast<int>(vehicle_mass.size()); }
  /// n identical vehicles.
  static TeamFlatnessParams uniform(int n, double vehicle_mass, double load_mass, double cable_length,
                                    const Mat3& inertia, double gravity = kDefaultGravity);
};

/// Flat outputs and their time derivatives at one instant.
struct FlatOutputs {
  std::array<Vec3, kLoadDerivatives> load{};                   // [m, m/s, ...] x_L^(k), k = 0..6
  std::vector<std::array<Vec3, kTensionDerivatives>> tension;  // [N, N/s, ...] T_i^(k) for i = 2..n
};

/// State and inputs of one vehicle recovered from the flat outputs.
struct VehicleFlatState {
  std::array<Vec3, kTensionDerivatives> tension{};  // [N..] T_i^(k), k = 0..4 (force on the load)
  std::array<Vec3, 5> q{};          // cable direction q_i (load -> vehicle) and 4 derivatives
  std::array<Vec3, 5> position{};   // [m, m/s, m/s^2, m/s^3, m/s^4] x_i^(k)   seed (A.3)
  Mat3 rotation = Mat3::Identity(); // R_i, body -> world   seed (A.4)
  Quat attitude = Quat::Identity(); // same as quaternion (w, x, y, z)
  double thrust = 0.0;              // [N] f_i   seed (A.5)
  double thrust_rate = 0.0;         // [N/s] df_i/dt   seed (A.15)
  double thrust_accel = 0.0;        // [N/s^2]
  Vec3 omega = Vec3::Zero();        // [rad/s] body rates [p q r]   seed (A.8)-(A.13)
  Vec3 omega_dot = Vec3::Zero();    // [rad/s^2] body angular acceleration   seed (A.16)-(A.24)
  Vec3 moment = Vec3::Zero();       // [N m] M_i = J dOmega + Omega x J Omega (body frame)
};

struct TeamFlatState {
  std::array<Vec3, kLoadDerivatives> load{};  // x_L^(k), copied from the input
  std::vector<VehicleFlatState> vehicles;     // n entries, vehicle 1 first
};

/// Maps flat outputs to the full state and inputs. Throws InvalidInput when the sizes do not
/// match `params` or a parameter is non-positive. Degenerate configurations (zero tension,
/// zero thrust, thrust direction parallel to x_C) produce non-finite values; callers check
/// `all_finite`.
class TeamFlatness {
 public:
  explicit TeamFlatness(TeamFlatnessParams params);
  const TeamFlatnessParams& params() const { return params_; }

  /// T_1^(k), k = 0..4 from the load equation, seed (A.1):
  ///   T_1 = m_L (a_L + g e3) - sum_{i>=2} T_i.
  std::array<Vec3, kTensionDerivatives> first_tension(const FlatOutputs& z) const;

  /// Full map. `out` is resized on first use and then reused.
  void evaluate(const FlatOutputs& z, TeamFlatState& out) const;
  TeamFlatState evaluate(const FlatOutputs& z) const;

 private:
  TeamFlatnessParams params_;
};

/// Vehicle part of the map given its own tension history T_i^(0..4) (force on the load) and
/// the load derivatives x_L^(0..4); exposed for the tension stage and tests.
void vehicle_from_tension(const std::array<Vec3, kTensionDerivatives>& tension,
                          const std::array<Vec3, kLoadDerivatives>& load, double vehicle_mass,
                          double cable_length, const Mat3& inertia, double gravity,
                          VehicleFlatState& out);

/// Body rates of seed (A.8), (A.10), (A.13) for psi = 0 (signs for our conventions,
/// docs/team_flatness.md):
///   q = x_B . (m x_i''' + dT_i/dt) / f,   p = -y_B . (m x_i''' + dT_i/dt) / f,
///   r = q (e2 . z_B) / |e2 x z_B|.
/// An independent cross-check of the rates that `evaluate` computes from R^T dR/dt.
Vec3 body_rates_seed(const Mat3& rotation, double thrust, double vehicle_mass, const Vec3& jerk,
                     const Vec3& tension_rate);

bool all_finite(const TeamFlatState& s);

}  // namespace slung::flatness
