#pragma once
// In-memory scenario (format `slung-scenario/1`, docs/formats.md). Parsed and validated by
// slung/io/scenario_io.hpp; everything here is in SI units and already checked.
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slung/core/settings.hpp"
#include "slung/core/types.hpp"

namespace slung::map {
class PointMap;  // slung/map/point_map.hpp (module map; core only holds the pointer)
}

namespace slung {

enum class SystemKind { Single, Team };

struct Obstacle {
  enum class Shape { Ellipsoid, Box, Cylinder };
  Shape shape = Shape::Ellipsoid;
  std::string name;
  // Ellipsoid: center, semi_axes, yaw (about z) [rad].
  Vec3 center = Vec3::Zero();       // [m] (cylinder: z unused)
  Vec3 semi_axes = Vec3::Ones();    // [m]
  double yaw = 0.0;                 // [rad]
  // Box: axis-aligned min/max corners.
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // [m]
  // Vertical cylinder: center (x, y), radius, z range (may be +-infinity).
  double radius = 0.0;              // [m]
  double z_min = -1e9, z_max = 1e9; // [m]
};

/// Default gamma_h [s] of the time-delay model, identified against the truth model
/// (model::kDefaultHorizontalDelay, docs/model_time_delay.md).
inline constexpr double kDefaultAttitudeDelay = 0.119;

/// The scenario key of gamma_h.
inline constexpr const char* kAttitudeDelayKey = "vehicle.attitude_response.delay";
/// RK4 on the time-delay model's Pade pole -2/gamma_h is stable for 2 h / gamma_h < 2.785: the
/// planner and the MPC step at planner.dt and controller.dt, so gamma_h >= kMinDelayPerStep x the
/// larger of the two (0.0375 s at the default 0.05 s); below that the model's states blow up.
inline constexpr double kMinDelayPerStep = 0.75;
/// Throws InvalidInput (naming kAttitudeDelayKey) when `delay` is below kMinDelayPerStep x `dt`,
/// the step named by `dt_key`. Called by the reader and by the time-delay planner and MPC.
void check_delay_step(double delay, double dt, std::string_view dt_key);

/// The single vehicle's planning model of its attitude response (`vehicle.attitude_model`).
enum class AttitudeModel {
  FirstOrder,  // seed (2.9): roll~, pitch~ follow their setpoints, roll~' = a roll~ + b roll~_des
  TimeDelay,   // seed (2.8): the horizontal force follows the desired force vector after a delay
};

struct VehicleParams {
  double mass = 2.473;              // [kg] m_M
  double radius = 0.35;             // [m] r_M, safety ellipsoid
  double height = 0.3;              // [m] h_M, safety ellipsoid
  AttitudeModel attitude_model = AttitudeModel::FirstOrder;
  double attitude_a = -7.904;       // A_h of (2.9) [1/s]
  double attitude_b = 7.979;        // B_h of (2.9) [1/s]
  bool attitude_ab_given = false;   // a, b given in the scenario (required for first_order)
  double attitude_delay = kDefaultAttitudeDelay;  // [s] gamma_h of (2.8)
  double thrust_min = 0.0;          // [N] (0 -> default set by the parser, docs/formats.md)
  double thrust_max = 0.0;          // [N]
  double max_tilt = 0.6108652381980153;  // [rad] 35 deg
  Vec3 inertia{0.03, 0.03, 0.05};   // [kg m^2] diagonal, truth model only
};

struct LoadParams {
  double mass = 0.152;              // [kg] m_L
  double radius = 0.05;             // [m] r_L
};

struct CableParams {
  double length = 1.2;              // [m] l
  double radius = 0.1;              // [m] r_C, safety ellipsoid
};

struct WorldParams {
  bool has_bounds = false;
  Vec3 lower = Vec3(-1e9, -1e9, 0.0);  // [m] floor at lower.z()
  Vec3 upper = Vec3(1e9, 1e9, 1e9);
  double floor_z() const { return lower.z(); }
};

struct TeamParams {
  int count = 3;
  double min_separation = 0.6;      // [m] between vehicle centres
};

struct Scenario {
  std::string source;               // file name (for messages)
  std::string name;
  SystemKind system = SystemKind::Single;
  double gravity = kDefaultGravity; // [m/s^2]
  VehicleParams vehicle;
  LoadParams load;
  CableParams cable;
  TeamParams team;                  // system: team only
  Vec3 start_load = Vec3(0, 0, 1);  // [m] load at rest, cable vertical
  Vec3 goal_load = Vec3(6, 0, 1);   // [m]
  std::vector<Obstacle> obstacles;
  WorldParams world;
  PlannerSettings planner;
  ControllerSettings controller;
  SimulationSettings simulation;
  TeamPlannerSettings team_planner;
  /// `map:` (docs/maps.md): the files' keys, and the map read from them (null: no map). Its
  /// occupied space counts as obstacles for both planners, the checks and the metrics, together
  /// with `obstacles`.
  SceneMapSettings map;
  std::shared_ptr<const map::PointMap> point_map;
};

}  // namespace slung
