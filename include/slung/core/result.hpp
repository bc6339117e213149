#pragma once
// In-memory result (format `slung-result/1`, docs/formats.md), written by slung/io/result_io.hpp
// (the JSON is built there only: metrics, timing and extras are typed, slung/core/metrics.hpp).
#include <optional>
#include <string>
#include <vector>

#include "slung/core/metrics.hpp"
#include "slung/core/scenario.hpp"
#include "slung/core/status.hpp"
#include "slung/core/types.hpp"

namespace slung {

struct VehicleTrack {
  std::vector<Vec3> position;       // [m]
  std::vector<Vec3> velocity;       // [m/s]
  std::vector<Quat> attitude;       // body -> world, serialized [w, x, y, z]
  std::vector<double> thrust;       // [N] collective thrust magnitude
};

struct CableTrack {
  std::vector<Vec3> tension;        // [N] tension force the cable applies to the load
};

/// Uniformly sampled (step <= 0.01 s) states of a model, not interpolated positions.
struct Trajectory {
  std::vector<double> t;            // [s]
  std::vector<Vec3> load_position;  // [m]
  std::vector<Vec3> load_velocity;  // [m/s]
  std::vector<VehicleTrack> vehicles;
  std::vector<CableTrack> cables;
  std::size_t size() const { return t.size(); }
};

struct Result {
  std::string system = "single";    // single | team
  std::string command = "plan";     // plan | simulate
  Status status = Status::Solved;
  std::string message;
  ResultTiming timing;              // by command, e.g. SinglePlanTiming
  ResultMetrics metrics;            // by command, e.g. SinglePlanMetrics
  Trajectory trajectory;
  std::optional<Trajectory> reference;  // simulate: what was being tracked at each time
  std::optional<Scenario> scenario;     // written normalized (io::scenario_to_json), for viewers; absent: {}
  ResultExtras extras;                  // optional top-level keys (corridors, sectors, ...)

  /// The metrics or timing of one kind, nullptr when the result holds another kind (a team
  /// simulate whose plan failed holds the plan's).
  template <class M>
  const M* metrics_as() const { return std::get_if<M>(&metrics); }
  template <class T>
  const T* timing_as() const { return std::get_if<T>(&timing); }
};

}  // namespace slung
