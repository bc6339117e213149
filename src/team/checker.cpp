// Dense team-trajectory checker, see include/slung/team/checker.hpp.
#include "slung/team/checker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "slung/geometry/clearance.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/map/point_map.hpp"
#include "slung/team/map.hpp"

namespace slung::team {

CheckReport check_team_trajectory(const Scenario& sc, const Trajectory& tr, double Tmin, double Tmax,
                                  const CheckerSettings& st) {
  CheckReport rep;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(tr.vehicles.size());
  const std::size_t N = tr.size();
  bool collision = false;
  auto fail = [&](bool is_collision, const std::string& what) {
    if (is_collision) collision = true;
    rep.failures.push_back(what);
  };
  if (N == 0 || n == 0 || static_cast<int>(tr.cables.size()) != n) {
    rep.failures.push_back("trajectory: empty or vehicles/cables size mismatch");
    rep.status = Status::Infeasible;
    return rep;
  }
  const double l = sc.cable.length;
  const double rv = sc.vehicle.radius, rc = sc.cable.radius, rL = sc.load.radius;
  double max_step = 0, max_len_err = 0, max_dir_err = 0, min_T = kInf, max_T = 0, min_sep = kInf;
  double min_clear_vehicle = kInf, min_clear_cable = kInf, min_clear_load = kInf, min_floor = kInf;
  double min_bounds = kInf, min_thrust = kInf, max_thrust = 0, max_tilt = 0;
  // first failing time of each check, reported once
  double t_len = -1, t_dir = -1, t_T = -1, t_sep = -1, t_veh = -1, t_cab = -1, t_load = -1, t_floor = -1,
         t_bounds = -1, t_thrust = -1, t_tilt = -1;
  auto mark = [](double& slot, double t) {
    if (slot < 0) slot = t;
  };
  const bool check_thrust = sc.vehicle.thrust_max > sc.vehicle.thrust_min && sc.vehicle.thrust_max > 0;
  std::vector<Vec3> x(static_cast<std::size_t>(n));
  // The obstacles within reach of the team (the load, the cables and the vehicles within
  // l + r + kReportRange of the load path), through an index of bounding balls; all of them when
  // none is that close, so that the clearances stay exact (docs/maps.md).
  std::vector<Obstacle> near_storage;
  const std::vector<Obstacle>& near = obstacles_near_path(sc, tr.load_position, l + std::max(rv, rc) + geometry::kReportRange,
                                                          near_storage);
  for (std::size_t s = 0; s < N; ++s) {
    const double t = tr.t[s];
    if (s > 0) max_step = std::max(max_step, t - tr.t[s - 1]);
    const Vec3& xL = tr.load_position[s];
    // load
    for (const auto& ob : near) {
      const double d = geometry::signed_distance(ob, xL) - rL;
      min_clear_load = std::min(min_clear_load, d);
      if (d < -st.clearance_tol) mark(t_load, t);
    }
    if (sc.point_map) {  // the map's true geometry (docs/maps.md)
      const double d = sc.point_map->distance(xL) - rL;
      min_clear_load = std::min(min_clear_load, d);
      if (d < -st.clearance_tol) mark(t_load, t);
    }
    min_floor = std::min(min_floor, xL.z() - rL - sc.world.floor_z());
    if (sc.world.has_bounds) {
      const double b = std::min((xL - Vec3::Constant(rL) - sc.world.lower).minCoeff(),
                                (sc.world.upper - xL - Vec3::Constant(rL)).minCoeff());
      min_bounds = std::min(min_bounds, b);
    }
    for (int i = 0; i < n; ++i) {
      const auto& V = tr.vehicles[i];
      x[i] = V.position[s];
      const Vec3 r = x[i] - xL;
      const double len = r.norm();
      const double le = std::abs(len - l);
      max_len_err = std::max(max_len_err, le);
      if (le > st.length_tol) mark(t_len, t);
      const Vec3& T = tr.cables[i].tension[s];
      const double Tn = T.norm();
      min_T = std::min(min_T, Tn);
      max_T = std::max(max_T, Tn);
      if (Tn < Tmin - st.tension_tol || Tn > Tmax + st.tension_tol) mark(t_T, t);
      const double ang = Tn > 0 && len > 0 ? std::acos(std::clamp(T.dot(r) / (Tn * len), -1.0, 1.0)) : M_PI;
      max_dir_err = std::max(max_dir_err, ang);
      if (ang > st.direction_tol) mark(t_dir, t);
      // clearances; obstacles farther than l + r from the load cannot touch this cable/vehicle
      for (const auto& ob : near) {
        const double dv = geometry::signed_distance(ob, x[i]) - rv;
        min_clear_vehicle = std::min(min_clear_vehicle, dv);
        if (dv < -st.clearance_tol) mark(t_veh, t);
        if (geometry::signed_distance(ob, xL) > len + rc) continue;
        const double dc = geometry::segment_signed_distance(ob, xL, x[i], st.cable_step) - rc;
        min_clear_cable = std::min(min_clear_cable, dc);
        if (dc < -st.clearance_tol) mark(t_cab, t);
      }
      if (sc.point_map) {
        const double dv = sc.point_map->distance(x[i]) - rv;
        min_clear_vehicle = std::min(min_clear_vehicle, dv);
        if (dv < -st.clearance_tol) mark(t_veh, t);
        const double dc = sc.point_map->segment_distance(xL, x[i]) - rc;
        min_clear_cable = std::min(min_clear_cable, dc);
        if (dc < -st.clearance_tol) mark(t_cab, t);
      }
      min_floor = std::min(min_floor, x[i].z() - rv - sc.world.floor_z());
      if (sc.world.has_bounds) {
        const double b = std::min((x[i] - Vec3::Constant(rv) - sc.world.lower).minCoeff(),
                                  (sc.world.upper - x[i] - Vec3::Constant(rv)).minCoeff());
        min_bounds = std::min(min_bounds, b);
      }
      const double f = V.thrust[s];
      min_thrust = std::min(min_thrust, f);
      max_thrust = std::max(max_thrust, f);
      if (check_thrust && (f < sc.vehicle.thrust_min - 1e-9 || f > sc.vehicle.thrust_max + 1e-9)) mark(t_thrust, t);
      const Vec3 zb = V.attitude[s].normalized() * Vec3::UnitZ();
      const double tilt = std::acos(std::clamp(zb.z(), -1.0, 1.0));
      max_tilt = std::max(max_tilt, tilt);
      if (tilt > sc.vehicle.max_tilt + 1e-9) mark(t_tilt, t);
      for (int j = 0; j < i; ++j) {
        const double d = (x[i] - x[j]).norm();
        min_sep = std::min(min_sep, d);
        if (d < sc.team.min_separation - st.clearance_tol) mark(t_sep, t);
      }
    }
    if (min_floor < -st.clearance_tol) mark(t_floor, t);
    if (sc.world.has_bounds && min_bounds < -st.clearance_tol) mark(t_bounds, t);
  }
  if (max_step > st.max_step) fail(false, fmt::format("sampling: step {:.4f} s > {:.4f} s", max_step, st.max_step));
  if (t_len >= 0) fail(false, fmt::format("cable length error {:.2e} m (first at t = {:.2f} s)", max_len_err, t_len));
  if (t_dir >= 0) fail(false, fmt::format("tension not along its cable: {:.2e} rad (t = {:.2f} s)", max_dir_err, t_dir));
  if (t_T >= 0)
    fail(false, fmt::format("tension outside [{:.3f}, {:.3f}] N: [{:.3f}, {:.3f}] (t = {:.2f} s)", Tmin, Tmax, min_T,
                            max_T, t_T));
  if (t_sep >= 0) fail(true, fmt::format("vehicle separation {:.3f} m < {:.3f} m (t = {:.2f} s)", min_sep,
                                         sc.team.min_separation, t_sep));
  if (t_veh >= 0) fail(true, fmt::format("vehicle clearance {:.3f} m (t = {:.2f} s)", min_clear_vehicle, t_veh));
  if (t_cab >= 0) fail(true, fmt::format("cable clearance {:.3f} m (t = {:.2f} s)", min_clear_cable, t_cab));
  if (t_load >= 0) fail(true, fmt::format("load clearance {:.3f} m (t = {:.2f} s)", min_clear_load, t_load));
  if (t_floor >= 0) fail(true, fmt::format("floor clearance {:.3f} m (t = {:.2f} s)", min_floor, t_floor));
  if (t_bounds >= 0) fail(true, fmt::format("outside the world bounds by {:.3f} m (t = {:.2f} s)", -min_bounds, t_bounds));
  if (t_thrust >= 0)
    fail(false, fmt::format("thrust outside [{:.2f}, {:.2f}] N: [{:.2f}, {:.2f}] (t = {:.2f} s)", sc.vehicle.thrust_min,
                            sc.vehicle.thrust_max, min_thrust, max_thrust, t_thrust));
  if (t_tilt >= 0)
    fail(false, fmt::format("tilt {:.1f} deg > {:.1f} deg (t = {:.2f} s)", max_tilt * 180 / M_PI,
                            sc.vehicle.max_tilt * 180 / M_PI, t_tilt));
  // null for what does not exist (+inf: no obstacle); a NaN is left for the writer to report
  auto finite_or_null = [](double v) { return std::isinf(v) ? std::nullopt : std::optional<double>(v); };
  TeamCheckMetrics& m = rep.metrics;
  m.samples = N;
  m.max_step_s = max_step;
  m.max_cable_length_error_m = max_len_err;
  m.max_tension_direction_error_rad = max_dir_err;
  m.min_tension_n = min_T;
  m.max_tension_n = max_T;
  m.tension_min_bound_n = Tmin;
  m.tension_max_bound_n = Tmax;
  m.min_separation_m = finite_or_null(min_sep);
  m.min_clearance_vehicle_m = finite_or_null(min_clear_vehicle);
  m.min_clearance_cable_m = finite_or_null(min_clear_cable);
  m.min_clearance_load_m = finite_or_null(min_clear_load);
  m.min_floor_clearance_m = min_floor;
  m.min_world_bounds_margin_m = finite_or_null(min_bounds);
  m.min_thrust_n = min_thrust;
  m.max_thrust_n = max_thrust;
  m.max_tilt_deg = max_tilt * 180 / M_PI;
  m.passed = rep.failures.empty();
  rep.status = rep.failures.empty() ? Status::Solved : (collision ? Status::Collision : Status::Infeasible);
  return rep;
}

}  // namespace slung::team
