#include "slung/plan/safety.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "slung/geometry/minkowski.hpp"

namespace slung::plan {

using model::Idx;
using model::State;

SafetyModel::SafetyModel(const Scenario& sc, const PlannerSettings& s)
    : method_(s.minkowski),
      r_vehicle_(sc.vehicle.radius),
      h_vehicle_(0.5 * sc.vehicle.height),
      r_cable_(sc.cable.radius),
      half_cable_(0.5 * sc.cable.length),
      r_load_(sc.load.radius),
      floor_(sc.world.floor_z()),
      f_min_(sc.vehicle.thrust_min),
      f_max_(sc.vehicle.thrust_max),
      cos_tilt_(std::cos(sc.vehicle.max_tilt)) {
  const double z_lo = sc.world.floor_z();
  const double z_hi = sc.world.has_bounds ? sc.world.upper.z() : z_lo + 10.0;
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    geometry::Ellipsoid e = geometry::enclosing_ellipsoid(sc.obstacles[i], z_lo, z_hi);
    if (s.margin > 0.0) {
      Eigen::SelfAdjointEigenSolver<Mat3> es(e.shape);
      Vec3 ax = es.eigenvalues().cwiseSqrt().array() + s.margin;
      e.shape = es.eigenvectors() * ax.cwiseAbs2().asDiagonal() * es.eigenvectors().transpose();
    }
    obstacles_.push_back({e, static_cast<int>(i)});
  }
  if (!(f_max_ > f_min_)) {  // parser fills defaults; keep the model usable when built by hand
    f_min_ = 0.0;
    f_max_ = 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  }
}

void SafetyModel::state_constraints(const State& x, double* c, State* grad) const {
  const Vec3 xL = x.segment<3>(Idx::xL), q = x.segment<3>(Idx::q);
  const double roll = x(Idx::roll), pitch = x(Idx::pitch);
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  const Vec3 nv(sp * cr, -sr, cp * cr);
  const Vec3 dn_droll(-sp * sr, -cr, -cp * sr), dn_dpitch(cp * cr, 0.0, -sp * cr);
  const double ql = q.norm();
  const Vec3 nc = q / ql;
  const Vec3 pv = xL + q, pc = xL + 0.5 * q;
  int j = 0;
  for (const auto& ob : obstacles_) {
    const Vec3& po = ob.ellipsoid.center;
    const Mat3& Qo = ob.ellipsoid.shape;
    // Vehicle: spheroid (r_M across, h_M/2 along the thrust axis) at x_L + q.
    const auto sv = geometry::spheroid_separation(pv - po, nv, r_vehicle_, h_vehicle_, Qo, method_);
    // Cable: spheroid (r_C across, l/2 along the cable) at x_L + q/2.
    const auto sc = geometry::spheroid_separation(pc - po, nc, r_cable_, half_cable_, Qo, method_);
    // Load: sphere r_L at x_L.
    const auto sl = geometry::spheroid_separation(xL - po, nc, r_load_, r_load_, Qo, method_);
    c[j] = sv.c;
    c[j + 1] = sc.c;
    c[j + 2] = sl.c;
    if (grad) {
      State& gv = grad[j];
      gv.setZero();
      gv.segment<3>(Idx::xL) = sv.dc_dp;
      gv.segment<3>(Idx::q) = sv.dc_dp;
      gv(Idx::roll) = sv.dc_dn.dot(dn_droll);
      gv(Idx::pitch) = sv.dc_dn.dot(dn_dpitch);
      State& gc = grad[j + 1];
      gc.setZero();
      gc.segment<3>(Idx::xL) = sc.dc_dp;
      // d nc / dq = (I - nc nc') / |q|
      gc.segment<3>(Idx::q) = 0.5 * sc.dc_dp + (sc.dc_dn - nc * nc.dot(sc.dc_dn)) / ql;
      State& gl = grad[j + 2];
      gl.setZero();
      gl.segment<3>(Idx::xL) = sl.dc_dp;
    }
    j += 3;
  }
  // Floor: load sphere and vehicle ellipsoid above the floor.
  c[j] = xL.z() - r_load_ - floor_;
  c[j + 1] = pv.z() - h_vehicle_ - floor_;
  if (grad) {
    grad[j].setZero();
    grad[j](Idx::xL + 2) = 1.0;
    grad[j + 1].setZero();
    grad[j + 1](Idx::xL + 2) = 1.0;
    grad[j + 1](Idx::q + 2) = 1.0;
  }
}

void SafetyModel::input_constraints(const model::Input& u, double* c, model::Input* grad) const {
  const double f = u(0), cr = std::cos(u(1)), sr = std::sin(u(1)), cp = std::cos(u(2)), sp = std::sin(u(2));
  // Scaled by the hover thrust so that all constraints are O(1).
  const double s = 1.0 / (0.5 * (f_min_ + f_max_));
  c[0] = (f - f_min_) * s;
  c[1] = (f_max_ - f) * s;
  c[2] = cr * cp - cos_tilt_;
  if (grad) {
    grad[0] = model::Input(s, 0, 0);
    grad[1] = model::Input(-s, 0, 0);
    grad[2] = model::Input(0, -sr * cp, -cr * sp);
  }
}

}  // namespace slung::plan
