// Truth model: taut-cable slung load + multirotor rigid body, derivation in docs/truth_model.md.
#include "slung/sim/truth_model.hpp"
#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::sim {

namespace {

void require_positive(double v, const char* field) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw InvalidInput(field, fmt::format("must be positive and finite, got {}", v));
}

// The truth step 1 / truth_rate, after checking the rates both truth models need.
double truth_step(const SimulationSettings& s) {
  settings::validate(s);
  return 1.0 / s.truth_rate;
}

// Default flight-controller gains with the scenario's thrust limits.
AttitudeControllerParams controller_params(const Scenario& sc) {
  AttitudeControllerParams c;
  c.thrust_min = sc.vehicle.thrust_min;
  c.thrust_max = sc.vehicle.thrust_max;
  return c;
}

}  // namespace

TruthParams TruthParams::from(const Scenario& sc, bool apply_mass_mismatch) {
  TruthParams p;
  const double scale = apply_mass_mismatch ? 1.0 + sc.simulation.mass_mismatch : 1.0;
  p.mass_vehicle = sc.vehicle.mass * scale;
  p.mass_load = sc.load.mass * scale;
  p.cable_length = sc.cable.length;
  p.gravity = sc.gravity;
  p.inertia = sc.vehicle.inertia;
  return p;
}

TruthState TruthState::at_rest(const Vec3& load_position, double cable_length, double yaw) {
  TruthState x;
  x.load_position = load_position;
  x.cable = Vec3(0, 0, cable_length);
  x.attitude = quat_from_zyx(0.0, 0.0, yaw);
  return x;
}

TruthVector pack(const TruthState& x) {
  TruthVector v;
  v.segment<3>(TruthIdx::xL) = x.load_position;
  v.segment<3>(TruthIdx::vL) = x.load_velocity;
  v.segment<3>(TruthIdx::q) = x.cable;
  v.segment<3>(TruthIdx::w) = x.cable_rate;
  v.segment<4>(TruthIdx::att) << x.attitude.w(), x.attitude.x(), x.attitude.y(), x.attitude.z();
  v.segment<3>(TruthIdx::rate) = x.body_rate;
  return v;
}

TruthState unpack(const TruthVector& v) {
  TruthState x;
  x.load_position = v.segment<3>(TruthIdx::xL);
  x.load_velocity = v.segment<3>(TruthIdx::vL);
  x.cable = v.segment<3>(TruthIdx::q);
  x.cable_rate = v.segment<3>(TruthIdx::w);
  x.attitude = Quat(v[TruthIdx::att], v[TruthIdx::att + 1], v[TruthIdx::att + 2], v[TruthIdx::att + 3]);
  x.body_rate = v.segment<3>(TruthIdx::rate);
  return x;
}

SlungDynamics::SlungDynamics(const TruthParams& p)
    : p_(p), body_(p.mass_vehicle, p.inertia, p.gravity) {
  require_positive(p.mass_load, "load.mass");
  require_positive(p.cable_length, "cable.length");
}

void SlungDynamics::derivative(const TruthVector& x, const Actuation& u, const ExternalForces& ext,
                               TruthVector& xdot, double* tension) const {
  const double mM = p_.mass_vehicle, mL = p_.mass_load, l = p_.cable_length;
  const Vec3 q = x.segment<3>(TruthIdx::q);
  const Vec3 w = x.segment<3>(TruthIdx::w);
  const Quat att(x[TruthIdx::att], x[TruthIdx::att + 1], x[TruthIdx::att + 2], x[TruthIdx::att + 3]);
  const Vec3 om = x.segment<3>(TruthIdx::rate);

  const Vec3 qdot = w.cross(q);
  // Relative acceleration x_M'' - x_L'' without the tension: gravity cancels.
  const Vec3 a_free = (MultirotorBody::thrust_vector(att, u.thrust) + ext.vehicle) / mM - ext.load / mL;
  // |q| = l  =>  q . q'' + |q'|^2 = 0 with q'' = a_free - T q (1/m_M + 1/m_L) / l.
  const double mu = mM * mL / (mM + mL);
  const double T = mu * (q.dot(a_free) + qdot.squaredNorm()) / l;

  xdot.segment<3>(TruthIdx::xL) = x.segment<3>(TruthIdx::vL);
  xdot.segment<3>(TruthIdx::vL) = (T / l * q + ext.load) / mL - p_.gravity * Vec3::UnitZ();
  xdot.segment<3>(TruthIdx::q) = qdot;
  // q x q'' = l^2 w' for w' . q = 0; the tension term is parallel to q.
  xdot.segment<3>(TruthIdx::w) = q.cross(a_free) / (l * l);
  xdot.segment<4>(TruthIdx::att) = MultirotorBody::quaternion_rate(att, om);
  xdot.segment<3>(TruthIdx::rate) = body_.angular_acceleration(om, u.moment);
  if (tension) *tension = T;
}

double SlungDynamics::tension(const TruthState& x, const Actuation& u, const ExternalForces& ext) const {
  TruthVector xd;
  double T = 0.0;
  derivative(pack(x), u, ext, xd, &T);
  return T;
}

void SlungDynamics::step(TruthVector& x, const Actuation& u, const ExternalForces& ext, double h,
                         double* min_tension, double* start_tension) const {
  TruthVector k1, k2, k3, k4;
  double t1, t2, t3, t4;
  derivative(x, u, ext, k1, &t1);
  derivative(x + 0.5 * h * k1, u, ext, k2, &t2);
  derivative(x + 0.5 * h * k2, u, ext, k3, &t3);
  derivative(x + h * k3, u, ext, k4, &t4);
  x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  project(x);
  if (min_tension) *min_tension = std::min(std::min(t1, t2), std::min(t3, t4));
  if (start_tension) *start_tension = t1;
}

void SlungDynamics::project(TruthVector& x) const {
  const double mM = p_.mass_vehicle, mL = p_.mass_load, l = p_.cable_length;
  const double r = mM / (mM + mL);
  Vec3 q = x.segment<3>(TruthIdx::q);
  Vec3 w = x.segment<3>(TruthIdx::w);
  const Vec3 xc = x.segment<3>(TruthIdx::xL) + r * q;            // centre of mass
  const Vec3 vc = x.segment<3>(TruthIdx::vL) + r * w.cross(q);   // its velocity
  const double qn = q.norm();
  SLUNG_ASSERT(qn > 0.0);
  const Vec3 n = q / qn;
  q = l * n;
  w -= w.dot(n) * n;
  x.segment<3>(TruthIdx::q) = q;
  x.segment<3>(TruthIdx::w) = w;
  x.segment<3>(TruthIdx::xL) = xc - r * q;
  x.segment<3>(TruthIdx::vL) = vc - r * w.cross(q);
  x.segment<4>(TruthIdx::att).normalize();
}

double SlungDynamics::energy(const TruthState& x) const {
  const double mM = p_.mass_vehicle, mL = p_.mass_load;
  const Vec3 vM = x.vehicle_velocity();
  const double kinetic = 0.5 * mL * x.load_velocity.squaredNorm() + 0.5 * mM * vM.squaredNorm() +
                         body_.rotational_energy(x.body_rate);
  const double potential = p_.gravity * (mL * x.load_position.z() + mM * x.vehicle_position().z());
  return kinetic + potential;
}

Vec3 SlungDynamics::momentum(const TruthState& x) const {
  return p_.mass_load * x.load_velocity + p_.mass_vehicle * x.vehicle_velocity();
}

SlungTruthModel::SlungTruthModel(const TruthParams& p, const AttitudeControllerParams& ctrl,
                                 const SimulationSettings& s)
    : dyn_(p), fc_(ctrl, p.inertia, s), h_(0.0) {
  h_ = truth_step(s);
  reset(TruthState::at_rest(Vec3::Zero(), p.cable_length), hover_setpoint());
}

SlungTruthModel SlungTruthModel::from(const Scenario& sc) {
  return SlungTruthModel(TruthParams::from(sc, true), controller_params(sc), sc.simulation);
}

void SlungTruthModel::reset(const TruthState& x0, const AttitudeSetpoint& initial, double t0) {
  t0_ = t0;
  k_ = 0;
  xv_ = pack(x0);
  dyn_.project(xv_);
  x_ = unpack(xv_);
  fc_.reset(initial, t0);
  u_ = fc_.held();
}

TruthStepInfo SlungTruthModel::step(const ExternalForces& ext) {
  TruthStepInfo info;
  const double t = time();
  // The controller runs at the first truth step at or after each of its sample times (exactly on
  // them when truth_rate is a multiple of attitude_rate, as with the defaults 1000/500 Hz).
  u_ = fc_.actuation(t, x_.attitude, x_.body_rate, &info.controller_updated);
  info.actuation = u_;
  const Vec3 cable = x_.cable;
  dyn_.step(xv_, u_, ext, h_, &info.min_tension, &info.tension);
  info.tension_force = info.tension / params().cable_length * cable;
  x_ = unpack(xv_);
  ++k_;
  return info;
}

AttitudeSetpoint SlungTruthModel::hover_setpoint(double yaw) const {
  AttitudeSetpoint sp;
  sp.thrust = (params().mass_vehicle + params().mass_load) * params().gravity;
  sp.yaw = yaw;
  return sp;
}

// ---- elastic cable ---------------------------------------------------------------------------

ElasticSlungTruthModel::ElasticSlungTruthModel(const TruthParams& p, const CableSpring& cable,
                                               const AttitudeControllerParams& ctrl, const SimulationSettings& s)
    : p_(p), cable_(cable), body_(p.mass_vehicle, p.inertia, p.gravity), fc_(ctrl, p.inertia, s), h_(0.0) {
  require_positive(p.mass_load, "load.mass");
  require_positive(p.cable_length, "cable.length");
  require_positive(cable.rest_length, "cable");
  require_positive(cable.stiffness, "cable");
  if (!(cable.damping >= 0.0)) throw InvalidInput("cable", "damping must be non-negative");
  h_ = truth_step(s);
  reset(TruthState::at_rest(Vec3::Zero(), p.cable_length), hover_setpoint());
}

ElasticSlungTruthModel ElasticSlungTruthModel::from(const Scenario& sc) {
  const TruthParams tp = TruthParams::from(sc, true);
  const double mu = sc.load.mass * sc.vehicle.mass / (sc.load.mass + sc.vehicle.mass);
  const CableSpring cable = cable_from_static_stretch(sc.cable.length, sc.load.mass * sc.gravity, mu,
                                                      std::min(1e-3, 0.01 * sc.cable.length), 1.0);
  return ElasticSlungTruthModel(tp, cable, controller_params(sc), sc.simulation);
}

void ElasticSlungTruthModel::reset(const TruthState& x0, const AttitudeSetpoint& initial, double t0) {
  t0_ = t0;
  k_ = 0;
  const Quat q = x0.attitude.normalized();
  xv_.segment<3>(0) = x0.load_position;
  xv_.segment<3>(3) = x0.load_velocity;
  xv_.segment<3>(6) = x0.vehicle_position();
  xv_.segment<3>(9) = x0.vehicle_velocity();
  xv_.segment<4>(12) << q.w(), q.x(), q.y(), q.z();
  xv_.segment<3>(16) = x0.body_rate;
  fc_.reset(initial, t0);
  u_ = fc_.held();
  refresh_state();
}

void ElasticSlungTruthModel::refresh_state() {
  x_.load_position = xv_.segment<3>(0);
  x_.load_velocity = xv_.segment<3>(3);
  const Vec3 q = xv_.segment<3>(6) - x_.load_position;
  x_.cable = q;
  x_.cable_rate = q.cross(Vec3(xv_.segment<3>(9)) - x_.load_velocity) / std::max(q.squaredNorm(), 1e-12);
  x_.attitude = Quat(xv_(12), xv_(13), xv_(14), xv_(15));
  x_.body_rate = xv_.segment<3>(16);
}

void ElasticSlungTruthModel::derivative(const Vector& x, const ExternalForces& ext, Vector& xd,
                                        double* signed_tension) const {
  const Vec3 xl = x.segment<3>(0), vl = x.segment<3>(3);
  RigidBodyState b;
  b.position = x.segment<3>(6);
  b.velocity = x.segment<3>(9);
  b.attitude = Quat(x(12), x(13), x(14), x(15));
  b.body_rate = x.segment<3>(16);
  const Vec3 T = cable_force(cable_, b.position, b.velocity, xl, vl);
  if (signed_tension) *signed_tension = cable_tension_signed(cable_, b.position, b.velocity, xl, vl);
  const RigidBodyDerivative d = body_.derivative(b, u_, ext.vehicle - T);
  xd.segment<3>(0) = vl;
  xd.segment<3>(3) = (T + ext.load) / p_.mass_load - p_.gravity * Vec3::UnitZ();
  xd.segment<3>(6) = d.velocity;
  xd.segment<3>(9) = d.acceleration;
  xd.segment<4>(12) = d.attitude_rate;
  xd.segment<3>(16) = d.angular_acceleration;
}

TruthStepInfo ElasticSlungTruthModel::step(const ExternalForces& ext) {
  TruthStepInfo info;
  u_ = fc_.actuation(time(), x_.attitude, x_.body_rate, &info.controller_updated);
  info.actuation = u_;
  Vector k1, k2, k3, k4, tmp;
  double T1 = 0, T2 = 0, T3 = 0, T4 = 0;
  derivative(xv_, ext, k1, &T1);
  tmp = xv_ + 0.5 * h_ * k1;
  derivative(tmp, ext, k2, &T2);
  tmp = xv_ + 0.5 * h_ * k2;
  derivative(tmp, ext, k3, &T3);
  tmp = xv_ + h_ * k3;
  derivative(tmp, ext, k4, &T4);
  info.tension = T1;
  info.min_tension = std::min(std::min(T1, T2), std::min(T3, T4));
  info.tension_force = cable_force(cable_, xv_.segment<3>(6), xv_.segment<3>(9), xv_.segment<3>(0), xv_.segment<3>(3));
  xv_ += (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  xv_.segment<4>(12).normalize();
  ++k_;
  refresh_state();
  return info;
}

double ElasticSlungTruthModel::tension(const ExternalForces&) const {
  return cable_force(cable_, xv_.segment<3>(6), xv_.segment<3>(9), xv_.segment<3>(0), xv_.segment<3>(3)).norm();
}

AttitudeSetpoint ElasticSlungTruthModel::hover_setpoint(double yaw) const {
  AttitudeSetpoint sp;
  sp.thrust = (p_.mass_vehicle + p_.mass_load) * p_.gravity;
  sp.yaw = yaw;
  return sp;
}

}  // namespace slung::sim
