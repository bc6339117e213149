#pragma once
// Multirotor rigid body of the truth model (seed (2.1)/(2.2), last two lines), kept separate from
// the cable so that the team truth model can reuse it. Conventions and derivation:
// docs/truth_model.md. World frame z up, gravity -g e3; attitude quaternion body -> world stored
// (w, x, y, z); R = Rz(yaw) Ry(pitch) Rx(roll) (ZYX Euler); body rates Omega in the body frame.
#include <Eigen/Core>

#include "slung/core/types.hpp"

namespace slung::sim {

using Vec4 = Eigen::Vector4d;  // quaternion derivative (w, x, y, z)

/// Free multirotor state (the team model integrates one per vehicle).
struct RigidBodyState {
  Vec3 position = Vec3::Zero();   // [m] world
  Vec3 velocity = Vec3::Zero();   // [m/s] world
  Quat attitude = Quat::Identity();  // body -> world
  Vec3 body_rate = Vec3::Zero();  // [rad/s] Omega, body frame
};

/// Time derivative of RigidBodyState (quaternion part as a 4-vector w, x, y, z).
struct RigidBodyDerivative {
  Vec3 velocity = Vec3::Zero();      // d position / dt [m/s]
  Vec3 acceleration = Vec3::Zero();  // d velocity / dt [m/s^2]
  Vec4 attitude_rate = Vec4::Zero(); // d quaternion / dt [1/s]
  Vec3 angular_acceleration = Vec3::Zero();  // d Omega / dt [rad/s^2]
};

/// Collective thrust along body z and body moments, the inputs u = [f, M] of seed (2.1).
struct Actuation {
  double thrust = 0.0;            // [N] f
  Vec3 moment = Vec3::Zero();     // [N m] M, body frame
};

/// Rigid body with diagonal inertia: m a = f R e3 - m g e3 + F_ext,
/// J dOmega/dt = M - Omega x J Omega, dq/dt = 1/2 q (x) [0, Omega]. Immutable; no allocation.
class MultirotorBody {
 public:
  /// Throws InvalidInput for a non-positive mass or inertia entry or a negative gravity.
  MultirotorBody(double mass, const Vec3& inertia_diag, double gravity);

  double mass() const { return mass_; }                 // [kg]
  const Vec3& inertia() const { return inertia_; }      // [kg m^2] diagonal of J
  double gravity() const { return gravity_; }           // [m/s^2]

  /// R e3 of a (not necessarily unit) quaternion: the body z axis in the world frame.
  static Vec3 body_z(const Quat& attitude);
  /// f R e3 [N].
  static Vec3 thrust_vector(const Quat& attitude, double thrust) { return thrust * body_z(attitude); }

  /// dq/dt = 1/2 q (x) [0, Omega], returned as (w, x, y, z).
  static Vec4 quaternion_rate(const Quat& attitude, const Vec3& body_rate);
  /// J^-1 (M - Omega x J Omega) [rad/s^2].
  Vec3 angular_acceleration(const Vec3& body_rate, const Vec3& moment) const;

  /// Full derivative of a free body under thrust, moments and an external world force
  /// (cable forces, wind) [N].
  RigidBodyDerivative derivative(const RigidBodyState& x, const Actuation& u, const Vec3& external_force) const;

  /// 1/2 Omega^T J Omega [J].
  double rotational_energy(const Vec3& body_rate) const;

 private:
  double mass_;
  Vec3 inertia_;
  double gravity_;
};

/// Rotation (body -> world) R = Rz(yaw) Ry(pitch) Rx(roll) as a unit quaternion.
Quat quat_from_zyx(double roll, double pitch, double yaw);
/// ZYX Euler angles (roll, pitch, yaw) [rad] of a unit quaternion; pitch in [-pi/2, pi/2].
Vec3 zyx_from_quat(const Quat& attitude);

/// Yaw-compensated tilt of seed (2.10): n = R e3 = R_y(pitch~) R_x(roll~) e3
/// = [sin(p~) cos(r~), -sin(r~), cos(p~) cos(r~)]. Independent of the model module on purpose.
Vec3 tilt_direction(double roll_t, double pitch_t);
/// Inverse of tilt_direction for a unit n (n_z > 0): roll~ = -asin(n_y), pitch~ = atan2(n_x, n_z).
void tilt_from_direction(const Vec3& n, double& roll_t, double& pitch_t);
/// (roll~, pitch~) of an attitude: tilt_from_direction(R e3).
void tilt_from_attitude(const Quat& attitude, double& roll_t, double& pitch_t);

/// ZYX roll/pitch setpoints that realise the yaw-compensated tilt (roll~, pitch~) at heading `yaw`:
/// solves Ry(pitch) Rx(roll) e3 = Rz(-yaw) n~ so that Rz(yaw) Ry(pitch) Rx(roll) e3 = n~.
void zyx_from_tilt(double roll_t, double pitch_t, double yaw, double& roll, double& pitch);

}  // namespace slung::sim
