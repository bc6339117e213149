#pragma once
// Attitude-response logs of the truth model (what a flight log holds for identification, seed
// 2.1.3): the vehicle with its load, from hover, is given a sequence of attitude setpoints (ZYX
// Euler, as PX4 logs vehicle_attitude_setpoint) and the truth model's attitude is recorded at every
// truth step. The thrust holds the altitude: f = (m_M + m_L) g / (cos roll cos pitch) of the
// setpoint. No position control (the vehicle drifts with the tilt; the attitude loop does not see
// it: the cable is attached at the centre of mass). Used by the identification tests
// (python/tests/test_identify.py, docs/identify.md).
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::sim {

struct AttitudeCommands {
  double dt = 0.01;                 // [s] command period; command k is held on [k dt, (k+1) dt)
  std::vector<double> roll;         // [rad] ZYX Euler roll setpoints
  std::vector<double> pitch;        // [rad] ZYX Euler pitch setpoints (same length)
  std::vector<double> yaw;          // [rad] ZYX Euler yaw setpoints (same length, or empty: 0)
};

struct AttitudeLog {
  std::vector<double> t;            // [s] time of every truth step (after it), t = (i+1) h
  std::vector<Quat> attitude;       // body -> world at t
  std::vector<double> roll_t, pitch_t;  // [rad] yaw-compensated tilt (seed (2.10)) at t
};

/// Flies the rigid-cable truth model of `sc` (vehicle, load, cable, simulation.truth_rate,
/// attitude_rate, setpoint_delay, mass_mismatch; no noise, no wind) through the commands, from
/// rest at the start position with yaw = yaw[0]. Throws InvalidInput naming `dt` when it is not a
/// positive multiple of the truth step, `pitch`/`yaw` for a length that differs from `roll`, and
/// any command that is not finite or tilts beyond 60 deg.
AttitudeLog fly_attitude_commands(const Scenario& sc, const AttitudeCommands& cmd);

}  // namespace slung::sim
