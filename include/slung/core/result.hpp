#pragma once
// In-memory result (format `slung-result/1`, docs/formats.md), written by slung/io/result_io.hpp.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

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
  nlohmann::json timing = nlohmann::json::object();
  nlohmann::json metrics = nlohmann::json::object();
  Trajectory trajectory;
  std::optional<Trajectory> reference;  // simulate: what was being tracked at each time
  nlohmann::json scenario = nlohmann::json::object();  // normalized scenario, for viewers
  nlohmann::json extras = nlohmann::json::object();    // optional fields (corridors, sectors, ...)
};

}  // namespace slung
