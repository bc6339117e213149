#include "slung/control/mpc.hpp"

#include "slung/core/settings_table.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/plan/safety.hpp"

namespace slung::control {

using model::Idx;
using model::Input;
using model::State;

// Tracking cost (2.27) around a time-varying reference (x*, u*). The seed regularizes toward the
// hover input u_des; we regularize toward the planned input u*, which is the planner's feedforward
// (identical to u_des at rest). docs/controller.md.
template <class M>
class BasicMpc<M>::TrackingCost final : public solver::TrajectoryCost<M> {
 public:
  TrackingCost(const ControllerSettings& s, int hmax) : dt_(s.dt), xr_(hmax + 1), ur_(hmax + 1) {
    plan::model_weights<M>(s, Q_, L_, R_);
    if constexpr (M::kAxisFromInput) jump_w_ = s.time_delay_jump_weight;
  }
  double stage(int k, const State& x, const Input& u) const override {
    const State dx = x - xr_[k];
    const Input du = u - ur_[k];
    double jump = 0.0;
    if constexpr (M::kAxisFromInput) jump = plan::time_delay_jump(jump_w_, x, u);
    return 0.5 * dt_ * (dx.dot(Q_.cwiseProduct(dx)) + du.dot(R_.cwiseProduct(du))) + dt_ * jump;
  }
  double terminal(const State& x) const override {
    const State dx = x - xr_[H_];
    return 0.5 * dx.dot(L_.cwiseProduct(dx));
  }
  void stage_expansion(int k, const State& x, const Input& u, solver::StageExpansion<M>& e) const override {
    e.lx = dt_ * Q_.cwiseProduct(x - xr_[k]);
    e.lxx = (dt_ * Q_).asDiagonal();
    e.lu = dt_ * R_.cwiseProduct(u - ur_[k]);
    e.luu = (dt_ * R_).asDiagonal();
    e.lux.setZero();
    if constexpr (M::kAxisFromInput) plan::add_time_delay_jump(jump_w_, dt_, x, u, e);
  }
  void terminal_expansion(const State& x, State& vx, model::StateMatrix& vxx) const override {
    vx = L_.cwiseProduct(x - xr_[H_]);
    vxx = L_.asDiagonal();
  }
  double dt_;
  double jump_w_ = 0.0;  // time-delay model: ControllerSettings::time_delay_jump_weight
  int H_ = 0;
  State Q_, L_;
  Input R_;
  std::vector<State> xr_;
  std::vector<Input> ur_;
};

namespace {
ControllerSettings checked(const ControllerSettings& s) {
  settings::validate(s);
  return s;
}
}  // namespace

template <class M>
BasicMpc<M>::BasicMpc(const Scenario& sc)
    : s_(checked(plan::checked_for_model<M>(sc, sc.controller.dt, settings::key_of(&ControllerSettings::dt)).controller)),
      model_(M::from(sc)),
      nominal_(model_),
      cost_(std::make_unique<TrackingCost>(s_, s_.horizon_max)),
      slq_(model_, s_.horizon_max),
      goal_(sc.goal_load),
      u_prev_(s_.horizon_max) {
  limits_.f_min = sc.vehicle.thrust_min;
  limits_.f_max = plan::thrust_command_limit(
      sc, sc.vehicle.thrust_max > sc.vehicle.thrust_min ? sc.vehicle.thrust_max
                                                        : 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity);
  limits_.max_tilt = plan::tilt_setpoint_limit(sc);
  limits_.m_vehicle = sc.vehicle.mass;
  limits_.m_load = sc.load.mass;
  limits_.tension_min = s_.min_tension_ratio * sc.load.mass * sc.gravity;
}

const char* to_string(MpcStatus s) {
  switch (s) {
    case MpcStatus::Converged: return "converged";
    case MpcStatus::IterationLimit: return "iteration_limit";
    case MpcStatus::Stalled: return "stalled";
    case MpcStatus::Fallback: return "fallback";
  }
  return "unknown";
}

template <class M>
BasicMpc<M>::~BasicMpc() = default;

template <class M>
Input BasicMpc<M>::commanded_at(double t) const {
  // Latest command issued at or before t (hover if none).
  for (int i = 0; i < hist_n_; ++i) {
    const int j = (hist_head_ - 1 - i + kHistory) % kHistory;
    if (hist_t_[j] <= t + 1e-9) return hist_u_[j];
  }
  return model_.hover_input();
}

template <class M>
Input BasicMpc<M>::step(double t_now, const State& x_now, MpcStepInfo* info) {
  const double dt = s_.dt;
  // Delay compensation: the input computed now acts from t_now + delay, so predict the state there
  // with the inputs already on their way (commanded during the last `delay` seconds) and solve from it.
  double t = t_now;
  State x = x_now;
  if (s_.input_delay > 0.0) {
    const int n = std::max(1, static_cast<int>(std::ceil(s_.input_delay / 0.01 - 1e-9)));
    const double h = s_.input_delay / n;
    State xn;
    for (int i = 0; i < n; ++i) {
      model_.step(x, commanded_at(t - s_.input_delay), h, xn);
      x = xn;
      t += h;
    }
  }
  // Algorithm 3, lines 1-6: horizon proportional to the distance to the goal, within limits.
  const double df = (x.segment<3>(Idx::xL) - goal_).norm();
  const int H = std::clamp(static_cast<int>(std::lround(df * s_.k_adaptive)), s_.horizon_min, s_.horizon_max);
  TrackingCost& c = *cost_;
  c.H_ = H;
  for (int k = 0; k <= H; ++k) {
    if (ref_ && !ref_->empty()) {
      ref_->sample(t + k * dt, c.xr_[k], c.ur_[k]);
    } else {
      c.xr_[k] = model_.rest_state(goal_);
      c.ur_[k] = model_.hover_input();
    }
  }
  // Lines 7-10: nominal input. First solve: roll out the geometric controller along the reference;
  // afterwards: the previous SLQ solution shifted to the current time (warm start).
  const bool warm = have_prev_;
  if (warm) {
    const double s0 = (t - t_prev_) / dt;
    for (int k = 0; k < H; ++k) {
      const double s = std::min(s0 + k, static_cast<double>(h_prev_ - 1));
      const int i = static_cast<int>(std::floor(s));
      const double a = s - i;
      slq_.u_[k] = i + 1 < h_prev_ ? Input((1 - a) * u_prev_[i] + a * u_prev_[i + 1]) : u_prev_[h_prev_ - 1];
    }
  } else {
    State xs = x, xn;
    for (int k = 0; k < H; ++k) {
      const Vec3 acc = (c.xr_[k + 1].template segment<3>(Idx::vL) - c.xr_[k].template segment<3>(Idx::vL)) / dt;
      slq_.u_[k] = model_.input_for_force(nominal_.force(xs, c.xr_[k], acc));
      model_.step(xs, slq_.u_[k], dt, xn);
      xs = xn;
    }
  }
  plan::IlqrOptions opt;
  opt.max_iter = s_.max_iter;
  opt.rel_tol = s_.stop_tol;
  opt.max_line_search = s_.max_line_search;
  opt.k_line = s_.k_line;
  const plan::IlqrInfo r = slq_.solve(x, H, dt, c, opt);
  Input u = slq_.u_[0];
  bool fallback = false;
  if (r.numerical_error || !u.allFinite()) {
    const Vec3 acc = (c.xr_[1].template segment<3>(Idx::vL) - c.xr_[0].template segment<3>(Idx::vL)) / dt;
    u = model_.input_for_force(nominal_.force(x, c.xr_[0], acc));
    have_prev_ = false;
    fallback = true;
  } else {
    for (int k = 0; k < H; ++k) u_prev_[k] = slq_.u_[k];
    h_prev_ = H;
    t_prev_ = t;
    have_prev_ = true;
  }
  const bool tension_floor = limit_input(model_, limits_, x, u);
  hist_t_[hist_head_] = t_now;
  hist_u_[hist_head_] = u;
  hist_head_ = (hist_head_ + 1) % kHistory;
  hist_n_ = std::min(hist_n_ + 1, kHistory);
  if (info) {
    info->horizon = H;
    info->iterations = r.iterations;
    info->cost = r.cost;
    info->warm = warm;
    info->fallback = fallback;
    info->status = fallback ? MpcStatus::Fallback
                   : r.stalled ? MpcStatus::Stalled
                   : r.converged ? MpcStatus::Converged
                                 : MpcStatus::IterationLimit;
    info->tension_floor = tension_floor;
  }
  return u;
}

bool limit_input(const model::SlungFirstOrder&, const InputLimits& lim, const State& x, Input& u) {
  // The minimum cable tension (the thrust it needs at the state the input acts on; T is affine in
  // f), the thrust range, and the planner's tilt cone r^2 + p^2 <= t^2 on the setpoints.
  bool tension_floor = false;
  if (lim.tension_min > 0.0) {
    const double f_t = plan::thrust_for_tension(x, lim.tension_min, lim.m_vehicle, lim.m_load);
    if (u(0) < f_t) {
      u(0) = f_t;
      tension_floor = true;
    }
  }
  u(0) = std::clamp(u(0), lim.f_min, lim.f_max);
  const double tilt = std::hypot(u(1), u(2));
  if (tilt > lim.max_tilt) {
    const double s = lim.max_tilt / tilt;
    u(1) *= s;
    u(2) *= s;
  }
  return tension_floor;
}

bool limit_input(const model::SlungTimeDelay& m, const InputLimits& lim, const State& x, Input& u) {
  bool tension_floor = false;
  // The tension with the delivered force F = (2 x_F - u_xy, u_z) is affine in u_z with slope
  // k q^_z (k = m_L / (m_M + m_L)): raise u_z by what the model's tension lacks.
  if (lim.tension_min > 0.0) {
    const double slope = lim.m_load / (lim.m_vehicle + lim.m_load) * x.segment<3>(Idx::q).normalized().z();
    const double lack = lim.tension_min - m.tension(x, u);
    if (slope > 1e-6 && lack > 0.0) {
      u.z() += lack / slope;
      tension_floor = true;
    }
  }
  u.z() = std::clamp(u.z(), lim.f_min, lim.f_max);
  // |u| <= f_max and the tilt cone |u_xy| <= tan(t) u_z: the horizontal part is scaled down.
  const double r = std::hypot(u.x(), u.y());
  const double r_max = std::min(std::sqrt(std::max(0.0, lim.f_max * lim.f_max - u.z() * u.z())),
                                std::tan(lim.max_tilt) * u.z());
  if (r > r_max) {
    const double s = r_max / r;
    u.x() *= s;
    u.y() *= s;
  }
  return tension_floor;
}

template class BasicMpc<model::SlungFirstOrder>;
template class BasicMpc<model::SlungTimeDelay>;

}  // namespace slung::control
