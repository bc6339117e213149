// Team differential flatness, seed Appendix A. Derivation: docs/team_flatness.md.
//
// Every quantity is carried as a "jet": the value and its first K time derivatives. Products use
// the Leibniz rule and 1/g, sqrt(g) use their derivative recurrences, so the derivatives of
// q_i = T_i/|T_i|, x_i = x_L + l q_i, F_i = m_i (a_i + g e3) + T_i, z_B = F_i/|F_i|, x_B, y_B
// are exact (no finite differences).
#include "slung/flatness/team_flatness.hpp"

#include <cmath>
#include <string>

#include "slung/core/error.hpp"

namespace slung::flatness {
namespace {

constexpr int kJ = 4;  // highest derivative carried
using SJet = std::array<double, kJ + 1>;
using VJet = std::array<Vec3, kJ + 1>;

constexpr double binom(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// Derivatives up to order `ord` (<= kJ) only; higher entries are left untouched (callers use
// the orders they asked for).
SJet dot(const VJet& a, const VJet& b, int ord) {
  SJet r{};
  for (int k = 0; k <= ord; ++k)
    for (int j = 0; j <= k; ++j) r[k] += binom(k, j) * a[j].dot(b[k - j]);
  return r;
}

VJet scale(const SJet& s, const VJet& v, int ord) {
  VJet r{};
  for (int k = 0; k <= ord; ++k) {
    r[k].setZero();
    for (int j = 0; j <= k; ++j) r[k] += binom(k, j) * s[j] * v[k - j];
  }
  return r;
}

VJet cross(const VJet& a, const VJet& b, int ord) {
  VJet r{};
  for (int k = 0; k <= ord; ++k) {
    r[k].setZero();
    for (int j = 0; j <= k; ++j) r[k] += binom(k, j) * a[j].cross(b[k - j]);
  }
  return r;
}

SJet inverse(const SJet& g, int ord) {
  SJet h{};
  h[0] = 1.0 / g[0];
  for (int k = 1; k <= ord; ++k) {
    double s = 0.0;
    for (int j = 1; j <= k; ++j) s += binom(k, j) * g[j] * h[k - j];
    h[k] = -s * h[0];
  }
  return h;
}

SJet sqrt_jet(const SJet& g, int ord) {
  SJet s{};
  s[0] = std::sqrt(g[0]);
  for (int k = 1; k <= ord; ++k) {
    double acc = 0.0;
    for (int j = 1; j <= k - 1; ++j) acc += binom(k, j) * s[j] * s[k - j];
    s[k] = (g[k] - acc) / (2.0 * s[0]);
  }
  return s;
}

// u = v / |v| and |v|, with derivatives.
VJet normalize(const VJet& v, int ord, SJet* norm_out = nullptr) {
  const SJet n = sqrt_jet(dot(v, v, ord), ord);
  if (norm_out) *norm_out = n;
  return scale(inverse(n, ord), v, ord);
}

Vec3 vee(const Mat3& m) { return Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)) * 0.5; }


}  // namespace

TeamFlatnessParams TeamFlatnessParams::uniform(int n, double vehicle_mass, double load_mass,
                                               double cable_length, const Mat3& inertia,
                                               double gravity) {
  TeamFlatnessParams p;
  p.load_mass = load_mass;
  p.gravity = gravity;
  p.vehicle_mass.assign(static_cast<std::size_t>(n), vehicle_mass);
  p.cable_length.assign(static_cast<std::size_t>(n), cable_length);
  p.inertia.assign(static_cast<std::size_t>(n), inertia);
  return p;
}

TeamFlatness::TeamFlatness(TeamFlatnessParams params) : params_(std::move(params)) {
  const int n = params_.count();
  if (n < 2) throw InvalidInput("vehicles.count", "the team needs at least 2 vehicles, got " + std::to_string(n));
  if (!(params_.load_mass > 0.0)) throw InvalidInput("load.mass", "must be positive");
  if (!(params_.gravity > 0.0)) throw InvalidInput("gravity", "must be positive");
  if (static_cast<int>(params_.cable_length.size()) != n || static_cast<int>(params_.inertia.size()) != n)
    throw InvalidInput("vehicles", "cable_length and inertia need one entry per vehicle");
  for (int i = 0; i < n; ++i) {
    if (!(params_.vehicle_mass[i] > 0.0))
      throw InvalidInput("vehicle.mass", "must be positive, got " + std::to_string(params_.vehicle_mass[i]));
    if (!(params_.cable_length[i] > 0.0))
      throw InvalidInput("cable.length", "must be positive, got " + std::to_string(params_.cable_length[i]));
  }
}

std::array<Vec3, kTensionDerivatives> TeamFlatness::first_tension(const FlatOutputs& z) const {
  std::array<Vec3, kTensionDerivatives> t1{};
  for (int k = 0; k < kTensionDerivatives; ++k) {
    t1[k] = params_.load_mass * z.load[k + 2];  // seed (A.1)
    for (const auto& ti : z.tension) t1[k] -= ti[k];
  }
  t1[0].z() += params_.load_mass * params_.gravity;
  return t1;
}

void vehicle_from_tension(const std::array<Vec3, kTensionDerivatives>& tension,
                          const std::array<Vec3, kLoadDerivatives>& load, double m, double l,
                          const Mat3& inertia, double g, VehicleFlatState& out) {
  out.tension = tension;
  VJet T;
  for (int k = 0; k <= kJ; ++k) T[k] = tension[k];
  // (A.2) q = T/|T| (load -> vehicle), (A.3) x_i = x_L + l q.
  const VJet q = normalize(T, kJ);
  for (int k = 0; k <= kJ; ++k) {
    out.q[k] = q[k];
    out.position[k] = load[k] + l * q[k];
  }
  // Thrust vector F = f R e3 = m (a_i + g e3) + T and its two derivatives, (A.5), (A.14).
  VJet F;
  for (int k = 0; k <= 2; ++k) F[k] = m * out.position[k + 2] + T[k];
  F[0].z() += m * g;
  SJet f;
  const VJet zb = normalize(F, 2, &f);
  out.thrust = f[0];
  out.thrust_rate = f[1];
  out.thrust_accel = f[2];
  // Zero yaw: x_B = e2 x z_B / |e2 x z_B| (ZYX Euler, R = R_y R_x), y_B = z_B x x_B.
  VJet e2{};
  e2[0] = Vec3::UnitY();
  for (int k = 1; k <= kJ; ++k) e2[k].setZero();
  const VJet xb = normalize(cross(e2, zb, 2), 2);
  const VJet yb = cross(zb, xb, 2);
  Mat3 R, Rd, Rdd;
  R << xb[0], yb[0], zb[0];
  Rd << xb[1], yb[1], zb[1];
  Rdd << xb[2], yb[2], zb[2];
  out.rotation = R;
  out.attitude = Quat(R).normalized();
  // skew(Omega) = R^T dR;  d/dt skew(Omega) = R^T ddR + skew(Omega)^2   (dR^T dR = -skew(Omega)^2).
  const Mat3 W = R.transpose() * Rd;
  out.omega = vee(W);
  const Mat3 Wh = skew(out.omega);
  out.omega_dot = vee(R.transpose() * Rdd + Wh * Wh);
  out.moment = inertia * out.omega_dot + out.omega.cross(inertia * out.omega);
}

void TeamFlatness::evaluate(const FlatOutputs& z, TeamFlatState& out) const {
  const int n = params_.count();
  if (static_cast<int>(z.tension.size()) != n - 1)
    throw InvalidInput("tension", "expected " + std::to_string(n - 1) + " tension histories (T_2..T_n), got " +
                                      std::to_string(z.tension.size()));
  out.load = z.load;
  out.vehicles.resize(static_cast<std::size_t>(n));
  const auto t1 = first_tension(z);
  for (int i = 0; i < n; ++i) {
    const auto& Ti = i == 0 ? t1 : z.tension[static_cast<std::size_t>(i - 1)];
    vehicle_from_tension(Ti, z.load, params_.vehicle_mass[i], params_.cable_length[i], params_.inertia[i],
                         params_.gravity, out.vehicles[static_cast<std::size_t>(i)]);
  }
}

TeamFlatState TeamFlatness::evaluate(const FlatOutputs& z) const {
  TeamFlatState s;
  evaluate(z, s);
  return s;
}

Vec3 body_rates_seed(const Mat3& R, double f, double m, const Vec3& jerk, const Vec3& tension_rate) {
  const Vec3 h = m * jerk + tension_rate;
  const double q = R.col(0).dot(h) / f;   // seed (A.8)
  const double p = -R.col(1).dot(h) / f;  // seed (A.10)
  const Vec3 zb = R.col(2);
  const double r = q * zb.y() / Vec3::UnitY().cross(zb).norm();  // seed (A.13), psi = 0
  return Vec3(p, q, r);
}

bool all_finite(const TeamFlatState& s) {
  for (const auto& v : s.vehicles) {
    if (!std::isfinite(v.thrust) || !v.omega.allFinite() || !v.moment.allFinite() || !v.rotation.allFinite())
      return false;
    for (const auto& x : v.position)
      if (!x.allFinite()) return false;
  }
  return true;
}

}  // namespace slung::flatness
