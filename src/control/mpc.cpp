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
class Mpc::TrackingCost final : public plan::TrajectoryCost {
 public:
  TrackingCost(const ControllerSettings& s, int hmax) : dt_(s.dt), xr_(hmax + 1), ur_(hmax + 1) {
    for (int i = 0; i < model::kNx; ++i) {
      Q_(i) = s.q_diag[i];
      L_(i) = s.l_diag[i];
    }
    for (int i = 0; i < model::kNu; ++i) R_(i) = s.r_diag[i];
  }
  double stage(int k, const State& x, const Input& u) const override {
    const State dx = x - xr_[k];
    const Input du = u - ur_[k];
    return 0.5 * dt_ * (dx.dot(Q_.cwiseProduct(dx)) + du.dot(R_.cwiseProduct(du)));
  }
  double terminal(const State& x) const override {
    const State dx = x - xr_[H_];
    return 0.5 * dx.dot(L_.cwiseProduct(dx));
  }
  void stage_expansion(int k, const State& x, const Input& u, plan::StageExpansion& e) const override {
    e.lx = dt_ * Q_.cwiseProduct(x - xr_[k]);
    e.lxx = (dt_ * Q_).asDiagonal();
    e.lu = dt_ * R_.cwiseProduct(u - ur_[k]);
    e.luu = (dt_ * R_).asDiagonal();
    e.lux.setZero();
  }
  void terminal_expansion(const State& x, State& vx, model::StateMatrix& vxx) const override {
    vx = L_.cwiseProduct(x - xr_[H_]);
    vxx = L_.asDiagonal();
  }
  double dt_;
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

Mpc::Mpc(const Scenario& sc)
    : s_(checked(sc.controller)),
      model_(model::FirstOrderParams::from(sc)),
      nominal_(model_),
      cost_(std::make_unique<TrackingCost>(s_, s_.horizon_max)),
      slq_(model_, s_.horizon_max),
      goal_(sc.goal_load),
      u_prev_(s_.horizon_max) {
  f_min_ = sc.vehicle.thrust_min;
  f_max_ = sc.vehicle.thrust_max > sc.vehicle.thrust_min ? sc.vehicle.thrust_max
                                                         : 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  max_tilt_ = plan::tilt_setpoint_limit(sc);
  m_vehicle_ = sc.vehicle.mass;
  m_load_ = sc.load.mass;
  tension_min_ = s_.min_tension_ratio * sc.load.mass * sc.gravity;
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

Mpc::~Mpc() = default;

Input Mpc::commanded_at(double t) const {
  // Latest command issued at or before t (hover if none).
  for (int i = 0; i < hist_n_; ++i) {
    const int j = (hist_head_ - 1 - i + kHistory) % kHistory;
    if (hist_t_[j] <= t + 1e-9) return hist_u_[j];
  }
  return model_.hover_input();
}

Input Mpc::step(double t_now, const State& x_now, MpcStepInfo* info) {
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
      const Vec3 acc = (c.xr_[k + 1].segment<3>(Idx::vL) - c.xr_[k].segment<3>(Idx::vL)) / dt;
      slq_.u_[k] = nominal_.control(xs, c.xr_[k], acc);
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
    const Vec3 acc = (c.xr_[1].segment<3>(Idx::vL) - c.xr_[0].segment<3>(Idx::vL)) / dt;
    u = nominal_.control(x, c.xr_[0], acc);
    have_prev_ = false;
    fallback = true;
  } else {
    for (int k = 0; k < H; ++k) u_prev_[k] = slq_.u_[k];
    h_prev_ = H;
    t_prev_ = t;
    have_prev_ = true;
  }
  // Limits: the minimum cable tension (the thrust it needs at the state the input acts on; T is
  // affine in f), the thrust range, and the planner's tilt cone r^2 + p^2 <= t^2 on the setpoints
  // (plan::tilt_setpoint_limit), applied as a saturating low-level interface.
  bool tension_floor = false;
  if (tension_min_ > 0.0) {
    const double f_t = plan::thrust_for_tension(x, tension_min_, m_vehicle_, m_load_);
    if (u(0) < f_t) {
      u(0) = f_t;
      tension_floor = true;
    }
  }
  u(0) = std::clamp(u(0), f_min_, f_max_);
  const double tilt = std::hypot(u(1), u(2));
  if (tilt > max_tilt_) {
    const double s = max_tilt_ / tilt;
    u(1) *= s;
    u(2) *= s;
  }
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

}  // namespace slung::control
