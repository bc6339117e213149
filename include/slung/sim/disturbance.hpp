#pragma once
// Disturbances and sensing of the closed-loop simulator: a seeded, platform-independent random
// source, wind force = mean + Ornstein-Uhlenbeck gusts, mass mismatch, and the measurement that
// turns the truth state into the planning model's 14-state model::State with Gaussian noise.
// Conventions: docs/truth_model.md.
#include <cstdint>

#include "slung/core/random.hpp"
#include "slung/core/settings.hpp"
#include "slung/core/types.hpp"
#include "slung/model/first_order.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {

/// The project's generator (slung::Random, xoshiro256**) with normal sampling (Marsaglia polar
/// method), so a seed gives the same sequence on every platform and standard library.
class Rng {
 public:
  /// `stream` separates independent sequences drawn from one user seed (wind, sensors, ...).
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) : engine_(seed, stream) {}
  double uniform() { return engine_.uniform(); }  // in [0, 1), 53 random bits
  double normal();                  // N(0, 1)
  double normal(double stddev) { return stddev * normal(); }
  Vec3 normal3(double stddev) {     // x, y, z drawn in that order (not left to argument order)
    const double x = normal(stddev), y = normal(stddev);
    return Vec3(x, y, normal(stddev));
  }

 private:
  Random engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Stream ids used by the simulator's random sources.
struct RngStream {
  static constexpr std::uint64_t wind = 1, sensor = 2;
};

/// Wind force on the vehicle [N]: F = wind_mean + g(t), each component of g an Ornstein-Uhlenbeck
/// process with stationary standard deviation wind_gust_std and correlation time wind_gust_tau,
/// sampled exactly: g(t + dt) = e^(-dt/tau) g(t) + std sqrt(1 - e^(-2 dt/tau)) xi, g(0) ~ stationary.
class WindModel {
 public:
  /// InvalidInput for a negative gust std or a non-positive gust tau.
  WindModel(const SimulationSettings& s, std::uint64_t seed);
  const Vec3& force() const { return force_; }   // [N] current force
  const Vec3& gust() const { return gust_; }     // [N] current gust part
  /// Advances the process by dt [s] and returns the new force [N].
  const Vec3& advance(double dt);

 private:
  Vec3 mean_;
  double std_, tau_;
  Rng rng_;
  Vec3 gust_ = Vec3::Zero();
  Vec3 force_ = Vec3::Zero();
};

/// True masses = nominal * (1 + mismatch), vehicle and load (InvalidInput if mismatch <= -1).
TruthParams with_mass_mismatch(const TruthParams& nominal, double mismatch);

/// Noise-free 14-state model::State [x_L q v_L w roll~ pitch~] of a truth state
/// (roll~ = -asin(n_y), pitch~ = atan2(n_x, n_z), n = R e3).
model::State to_model_state(const TruthState& x);
/// Truth state matching a 14-state model state at heading `yaw` (body rates zero; q is projected
/// to the truth length if it differs); the simulator's initial condition.
TruthState from_model_state(const model::State& x, double yaw, double cable_length);

/// Measurement model: Gaussian noise with the standard deviations of SimulationSettings:
/// noise_position on x_L, noise_velocity on v_L, noise_cable_angle as a random small rotation of q
/// (perpendicular to q, |q| = l kept), noise_cable_rate on w (then projected perpendicular to the
/// measured q), noise_attitude on roll~ and pitch~.
class SensorModel {
 public:
  SensorModel(const SimulationSettings& s, std::uint64_t seed);  // InvalidInput for negative stds
  model::State measure(const TruthState& x);

 private:
  double s_pos_, s_vel_, s_att_, s_angle_, s_rate_;
  Rng rng_;
};

}  // namespace slung::sim
