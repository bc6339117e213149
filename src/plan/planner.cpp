#include "slung/plan/planner.hpp"
#include "slung/core/timing.hpp"

#include "slung/core/settings_table.hpp"
#include "slung/solver/augmented_lagrangian.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"

namespace slung::plan {

namespace {
bool debug_planner() {
  static const bool on = std::getenv("SLUNG_DEBUG_PLANNER") != nullptr;  // read once
  return on;
}
}  // namespace

using model::Idx;

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

// Augmented Lagrangian (2.24) for constraints c >= 0 in the Powell-Hestenes-Rockafellar form
//   phi(c) = (max(0, lambda - mu c)^2 - lambda^2) / (2 mu),
// whose multiplier update lambda <- max(0, lambda - mu c) is (2.26) with the sign kept >= 0: the
// generic layer (multipliers, penalties, updates, bounds) is solver::AlMultipliers; AlCost lays
// out the slung-specific constraint slots and evaluates them.
//
// The seed imposes the collision constraints at the nodes only (every dt = 0.05 s); at 5 m/s the
// load moves 25 cm between nodes and can cut through a thin obstacle. Here the state constraints
// are also imposed at the intermediate times t_k + j dt/S, j = 1..S-1 (S = dt / 0.01 s), on the
// continuous extension of the RK4 step from (x_k, u_k). That state depends only on the stage
// variables, so the stage-wise structure of iLQR is kept (docs/planner.md).
namespace {
// The stage block of model M after the state constraints: its input limits and the minimum
// tension, c(x_k, u_k) >= 0. `state_dependent(j)`: slot j depends on x (Gauss-Newton terms in x
// and u), else on u alone (its gradient in u and, as the limits are linear or concave, the
// curvature -a Hess c that the AL term's exact Hessian keeps).
template <class M>
struct StageBlock;
template <>
struct StageBlock<model::SlungFirstOrder> {
  static constexpr int n = SafetyModel::num_input() + 1;  // thrust min, max, tilt; tension
  static constexpr bool state_dependent(int j) { return j == n - 1; }
  static void values(const SafetyModel& s, const State& x, const Input& u, double* c) {
    s.input_constraints(u, c, nullptr);
    c[n - 1] = s.tension_constraint(x, u, nullptr, nullptr);
  }
  static void gradients(const SafetyModel& s, const State& x, const Input& u, State* gx, Input* gu) {
    double c[n];
    s.input_constraints(u, c, gu);
    s.tension_constraint(x, u, &gx[n - 1], &gu[n - 1]);
  }
  static Input curvature(const SafetyModel& s, int j) { return s.input_curvature(j); }
};
template <>
struct StageBlock<model::SlungTimeDelay> {
  static constexpr int n = SafetyModel::kTimeDelayStage;
  static constexpr bool state_dependent(int j) { return j >= 3; }
  static void values(const SafetyModel& s, const State& x, const Input& u, double* c) {
    s.time_delay_stage(x, u, c, nullptr, nullptr);
  }
  static void gradients(const SafetyModel& s, const State& x, const Input& u, State* gx, Input* gu) {
    double c[n];
    s.time_delay_stage(x, u, c, gx, gu);
  }
  static Input curvature(const SafetyModel&, int) { return Input::Zero(); }  // Gauss-Newton only
};
}  // namespace

template <class M>
class BasicPlanner<M>::AlCost final : public solver::TrajectoryCost<M> {
 public:
  using Block = StageBlock<M>;
  using StageExpansion = solver::StageExpansion<M>;
  static constexpr bool kInputAxis = M::kAxisFromInput;
  AlCost(const M& m, const SafetyModel& safety, const PlannerSettings& s, int N)
      : model_(m), safety_(safety), near_(s.near_active), N_(N), ns_(safety.num_state()), nu_(Block::n),
        dt_(s.dt) {
    model_weights<M>(s, Q_, L_, R_);  // (2.14)
    if constexpr (kInputAxis) jump_w_ = s.time_delay_jump_weight;
    hq_ = s.huber_radius * std::sqrt(Q_.head<3>().maxCoeff());
    hl_ = s.huber_radius * std::sqrt(L_.head<3>().maxCoeff());
    S_ = std::max(1, static_cast<int>(std::lround(s.dt / std::max(s.constraint_substep, 1e-6))));
    stride_ = S_ * ns_ + nu_;
    const std::size_t n = static_cast<std::size_t>((N + 1) * stride_);
    al_.resize(n);
    reset_multipliers(s);
    c_buf_.resize(std::max(ns_, nu_));
    sub_.resize(static_cast<std::size_t>(N) * S_);
    sub_next_.resize(N);
    cache_.resize(N + 1);
    theta_.resize(S_);
    for (int b = 0; b < S_; ++b) theta_[b] = static_cast<double>(b) / S_;
    sel_theta_.resize(S_);
    sel_n_.resize(S_);
    sg_.resize(S_);
    sx_.resize(S_);
    sA_.resize(S_);
    sB_.resize(S_);
    tw_.resize(static_cast<std::size_t>(S_) * std::max(ns_, 1));
    tg_.resize(static_cast<std::size_t>(S_) * std::max(ns_, 1));
    cval_.assign(n, 0.0);
    suffix_lb_.assign(N + 2, 0.0);
    gx_buf_.resize(ns_);
    gu_buf_.resize(ns_);
    sgu_.resize(S_);
    tgu_.resize(tg_.size());
    hover_ = model_.hover_input();
    // Culling per stage: a candidate list per state block (room for every obstacle: reserved
    // once, never exceeded), its scan flag, and scratch for a refresh and the certification.
    nob_ = static_cast<int>(safety.obstacles().size());
    const std::size_t blocks = static_cast<std::size_t>(N + 1) * static_cast<std::size_t>(S_);
    if (nob_ > 0) {
      list_.assign(blocks * static_cast<std::size_t>(nob_), 0);
      list_n_.assign(blocks, 0);
      scan_.assign(blocks, 1);
      tmp_.assign(2 * static_cast<std::size_t>(nob_), 0);
      cert_ids_.assign(static_cast<std::size_t>(nob_), 0);
    }
    far_ = std::max(1.0, 2.0 * near_);
  }

  void set_goal(const State& xf, const Input& ud) { xf_ = xf; ud_ = ud; }
  /// Forgets the cached constraint values (the safety model or the multipliers, on which the
  /// far-field skip depends, may have changed since the last solve).
  void reset_cache() {
    for (auto& c : cache_) c.valid = false;
    // Culling per stage (SafetyModel::stage_culling, read here: once per solve): every obstacle
    // slot of every state block holds the stand-in far_ until its block lists it, and the
    // multipliers, which a warm start may have set anywhere, are scanned once per block.
    cull_ = nob_ > 0 && safety_.stage_culling();
    if (!cull_) return;
    for (int k = 0; k <= N_; ++k)
      for (int b = 0; b < S_; ++b) std::fill_n(&cval_[off(k, b)], 3 * nob_, far_);
    std::fill(list_n_.begin(), list_n_.end(), 0);
    std::fill(scan_.begin(), scan_.end(), 1);
  }
  int stride() const { return stride_; }
  /// Cold multipliers: lambda = 0; mu = penalty_init, input constraints input_penalty_init (they
  /// are linear or carry their exact Hessian, so a stiffer start does not hurt the conditioning).
  void reset_multipliers(const PlannerSettings& s) {
    al_.reset(s.penalty_init);
    for (int k = 0; k <= N_; ++k)
      for (int j = 0; j < nu_; ++j) al_.mu[off_input(k) + j] = s.input_penalty_init;
  }
  std::vector<double>& lambda() { return al_.lambda; }
  std::vector<double>& mu() { return al_.mu; }

  // Tracking terms of (2.14) with a Huber position term: 0.5 dx' W dx on the load position while
  // its W-weighted norm r is below huber_w (huber_radius scaled by sqrt of the largest weight),
  // huber_w (r - huber_w / 2) beyond, so that a far goal pulls like one at huber_radius (a 50 m
  // move is not a 50 m spring; docs/planner.md). Value, gradient and (PSD) Hessian of that term.
  static double huber(const Vec3& e, const Vec3& w, double hw, Vec3* g, Mat3* H) {
    const Vec3 we = w.cwiseProduct(e);
    const double s = e.dot(we);
    if (hw <= 0.0 || s <= hw * hw) {
      if (g) *g = we;
      if (H) *H = w.asDiagonal();
      return 0.5 * s;
    }
    const double r = std::sqrt(s);
    if (g) *g = (hw / r) * we;
    if (H) *H = (hw / r) * Mat3(w.asDiagonal()) - (hw / (r * r * r)) * we * we.transpose();
    return hw * (r - 0.5 * hw);
  }
  // The time-delay model's stage cost adds the jump term (time_delay_jump).
  double quad_stage(const State& x, const Input& u) const {
    const State dx = x - xf_;
    const Input du = u - ud_;
    const double rest = dx.tail<model::kNx - 3>().dot(Q_.tail<model::kNx - 3>().cwiseProduct(dx.tail<model::kNx - 3>()));
    double jump = 0.0;
    if constexpr (kInputAxis) jump = time_delay_jump(jump_w_, x, u);
    return dt_ * (huber(dx.head<3>(), Q_.head<3>(), hq_, nullptr, nullptr) + 0.5 * rest +
                  0.5 * du.dot(R_.cwiseProduct(du)) + jump);
  }
  double quad_terminal(const State& x) const {
    const State dx = x - xf_;
    const double rest = dx.tail<model::kNx - 3>().dot(L_.tail<model::kNx - 3>().cwiseProduct(dx.tail<model::kNx - 3>()));
    return huber(dx.head<3>(), L_.head<3>(), hl_, nullptr, nullptr) + 0.5 * rest;
  }
  std::size_t off(int k, int b) const { return static_cast<std::size_t>(k * stride_ + b * ns_); }
  std::size_t off_input(int k) const { return static_cast<std::size_t>(k * stride_ + S_ * ns_); }
  // The stage block after the node and inter-node blocks: StageBlock<M>.
  // The input of stage k for the state constraints (the vehicle axis may depend on it); the
  // terminal node has none.
  const Input* stage_input(int k, const Input& u) const { return k < N_ ? &u : nullptr; }

  // Constraint values at (x_k, u_k) of the node block, the inputs and, on first use, the
  // inter-node states, cached per stage. The accepted line-search rollout, the next expansion,
  // the violation and multiplier update and the rollout that opens the next inner solve all visit
  // the same pair, so each value is computed once for all of them. The values depend on the
  // multipliers only through the far-field skip of SafetyModel::state_constraints, which returns
  // a positive lower bound for a zero multiplier; that is a valid value for as long as the
  // multiplier stays zero, and the update keeps it zero (max(0, 0 - mu c) = 0 for c > 0). The
  // skip threshold is near_active, so a near-active constraint always has its exact value.
  struct StageCache {
    State x;
    Input u;
    bool valid = false;       // x, u set; node and input values computed, certificate taken
    bool sub_states = false;  // inter-node states (and the step's end) integrated
    bool sub_values = false;  // inter-node values computed
    bool clear = false;       // SafetyModel::certified_clear over the interval
    double c_lower = 0.0;     // its lower bound of the inter-node constraints
  };
  const StageCache& values(int k, const State& x, const Input& u) const {
    StageCache& s = cache_[static_cast<std::size_t>(k)];
    if (s.valid && s.x == x && s.u == u) return s;
    s.x = x;
    s.u = u;
    s.valid = true;
    s.sub_states = false;
    s.sub_values = false;
    // The state at k = 0 is fixed, so its own constraints cannot be influenced: never evaluated.
    if (k > 0) state_values(k, 0, x, stage_input(k, u));
    s.clear = true;
    if (k < N_) {
      Block::values(safety_, x, u, &cval_[off_input(k)]);
      if (S_ > 1)
        s.clear = cull_ ? safety_.certified_clear_near(x, M::thrust_bound(x, u), dt_, s.c_lower, cert_ids_.data())
                        : safety_.certified_clear_thrust(x, M::thrust_bound(x, u), dt_, s.c_lower);
    }
    return s;
  }
  // ---- Culling per stage --------------------------------------------------------------------
  // Without it a state block evaluates every obstacle (those far away take the far-field bound of
  // SafetyModel::state_constraints). With it, block (k, b) lists the obstacles it evaluates,
  // sorted: those whose relevance radius reaches its state (SafetyModel::near_obstacles) and
  // those with a nonzero multiplier in it. Every other obstacle has a zero multiplier and, beyond
  // its radius, c > near_active: its augmented term, gradient and curvature are exactly zero, as
  // the far-field skip makes them, and its slots hold the stand-in far_ > near_active (the update
  // keeps such a multiplier zero, the penalty grows only on violations). The sums below visit the
  // listed slots in index order (the omitted terms are +0), so that the iterates are bitwise
  // those of the full evaluation (tested). The list after a refresh holds every obstacle with a
  // nonzero multiplier in the block: the multipliers change in update() only where c < 0 (a
  // listed slot), and after a warm start the block scans them all (scan_).
  int block(int k, int b) const { return k * S_ + b; }
  // Calls f(j) for the slots of block (k, b) that may be nonzero: every slot, or, culling, the
  // listed obstacles' and the floor's, in index order.
  template <class F>
  void for_slots(int k, int b, F&& f) const {
    if (!cull_) {
      for (int j = 0; j < ns_; ++j) f(j);
      return;
    }
    const int bl = block(k, b);
    const int* L = &list_[static_cast<std::size_t>(bl) * nob_];
    for (int t = 0, n = list_n_[static_cast<std::size_t>(bl)]; t < n; ++t)
      for (int r = 0; r < 3; ++r) f(3 * L[t] + r);
    f(ns_ - 2);
    f(ns_ - 1);
  }
  // The state constraints of block (k, b) at xs (stage input us) into cval_, refreshing its list.
  void state_values(int k, int b, const State& xs, const Input* us) const {
    double* c = &cval_[off(k, b)];
    const double* lam = &al_.lambda[off(k, b)];
    if (!cull_) {
      safety_.state_constraints(xs, us, c, nullptr, nullptr, lam, near_);
      return;
    }
    const auto bl = static_cast<std::size_t>(block(k, b));
    int* L = &list_[bl * nob_];
    int& n = list_n_[bl];
    auto has_lambda = [&](int i) { return lam[3 * i] != 0.0 || lam[3 * i + 1] != 0.0 || lam[3 * i + 2] != 0.0; };
    int m = 0;
    if (scan_[bl]) {
      for (int i = 0; i < nob_; ++i)
        if (has_lambda(i)) tmp_[m++] = i;
      scan_[bl] = 0;
    } else {
      for (int t = 0; t < n; ++t)
        if (has_lambda(L[t])) tmp_[m++] = L[t];
    }
    for (int t = 0; t < n; ++t) std::fill_n(c + 3 * L[t], 3, far_);
    // The near ones without a multiplier (those with one are in tmp_ already).
    const int end = m + safety_.near_obstacles(xs, &tmp_[static_cast<std::size_t>(m)]);
    for (int t = m; t < end; ++t)
      if (!has_lambda(tmp_[t])) tmp_[m++] = tmp_[t];  // m <= t: in place
    std::sort(tmp_.begin(), tmp_.begin() + m);
    std::copy(tmp_.begin(), tmp_.begin() + m, L);
    n = m;
    safety_.state_constraints_of(L, n, xs, us, c, nullptr, nullptr, lam, near_);
  }
  // True when the inter-node states of stage k carry no augmented term and need not be
  // integrated: their multipliers are zero and SafetyModel certifies every constraint positive.
  bool substeps_inactive(int k, const StageCache& s) const {
    if (S_ <= 1) return true;
    if (!s.clear) return false;
    if (!cull_) {
      for (std::size_t o = off(k, 1), o1 = off(k, S_); o < o1; ++o)
        if (al_.lambda[o] != 0.0) return false;
      return true;
    }
    for (int b = 1; b < S_; ++b) {
      const std::size_t o = off(k, b);
      if (scan_[static_cast<std::size_t>(block(k, b))]) {  // not listed since a warm start: every slot
        for (int j = 0; j < ns_; ++j)
          if (al_.lambda[o + j] != 0.0) return false;
        continue;
      }
      bool zero = true;
      for_slots(k, b, [&](int j) { zero = zero && al_.lambda[o + j] == 0.0; });
      if (!zero) return false;
    }
    return true;
  }
  // The inter-node states of stage k (after values()), sub[b] for b = 1..S-1, with their
  // constraint values in cval_: the continuous extension of the RK4 step from (x_k, u_k) at
  // t_k + b dt/S (SlungFirstOrder::step_dense: no extra evaluation of f; the step's end is kept
  // for known_step()).
  const State* inter_node(int k) const {
    StageCache& s = cache_[static_cast<std::size_t>(k)];
    State* sub = &sub_[static_cast<std::size_t>(k) * S_];
    if (!s.sub_states) {
      model_.step_dense(s.x, s.u, dt_, S_ - 1, theta_.data() + 1, sub_next_[k], sub + 1);
      s.sub_states = true;
    }
    if (!s.sub_values) {
      for (int b = 1; b < S_; ++b) state_values(k, b, sub[b], &s.u);
      s.sub_values = true;
    }
    return sub;
  }
  double phi_sum(std::size_t o, int n) const {
    double J = 0.0;
    for (int j = 0; j < n; ++j) J += al_.phi(o + j, cval_[o + j]);
    return J;
  }
  // The same over state block (k, b) (its slots that may be nonzero).
  double phi_block(int k, int b) const {
    const std::size_t o = off(k, b);
    double J = 0.0;
    for_slots(k, b, [&](int j) { J += al_.phi(o + j, cval_[o + j]); });
    return J;
  }
  // Whether any constraint of state block (k, b) (cached values) is active or near-active.
  bool block_needed(int k, int b) const {
    const std::size_t o = off(k, b);
    bool any = false;
    for_slots(k, b, [&](int j) {
      const double c = cval_[o + j];
      any = any || al_.weight(o + j, c) > 0.0 || (near_ > 0.0 && c < near_);
    });
    return any;
  }

  // The step integrated with the inter-node states of stage k (step_dense: bitwise model.step).
  bool known_step(int k, const State& x, const Input& u, State& next) const override {
    const StageCache& s = cache_[static_cast<std::size_t>(k)];
    if (!(s.valid && s.sub_states && s.x == x && s.u == u)) return false;
    next = sub_next_[k];
    return true;
  }

  double stage(int k, const State& x, const Input& u) const override {
    const StageCache& s = values(k, x, u);
    double J = quad_stage(x, u);
    if (k > 0) J += phi_block(k, 0);
    if (!substeps_inactive(k, s)) {
      inter_node(k);
      for (int b = 1; b < S_; ++b) J += phi_block(k, b);
    }
    return J + phi_sum(off_input(k), nu_);
  }
  double terminal(const State& x) const override {
    values(N_, x, hover_);
    return quad_terminal(x) + phi_block(N_, 0);
  }

  // The quadratic terms are >= 0 and phi(c, lambda, mu) >= -lambda^2 / (2 mu), so
  // -sum lambda^2 / (2 mu) over the slots of stages k..N bounds the cost of those stages from below.
  double suffix_lower_bound(int k) const override { return suffix_lb_[static_cast<std::size_t>(k)]; }
  /// Recomputes the bounds of suffix_lower_bound(); after every change of the multipliers or penalties.
  void refresh_bounds() {
    suffix_lb_[N_ + 1] = 0.0;
    for (int k = N_; k >= 0; --k) {
      double s = 0.0;
      for (int j = 0; j < stride_; ++j) {
        const std::size_t o = static_cast<std::size_t>(k * stride_ + j);
        s += al_.lower_bound(o);
      }
      suffix_lb_[k] = suffix_lb_[k + 1] + s;
    }
  }

  // Gauss-Newton terms of the active and near-active constraints of one state block, in that
  // state (under the stage input us, null: none): the gradient gx of its augmented terms and the
  // rank-one curvatures w[i] G[i] G[i]' (i < returned count; 0 when no constraint is active or
  // near-active). With an input-dependent axis (and gu non-null), also the gradient gu in u and
  // the terms' input parts Gu[i].
  int block_terms(int k, int b, const State& xs, const Input* us, State& gx, double* w, State* G,
                  Input* gu = nullptr, Input* Gu = nullptr) const {
    const std::size_t o = off(k, b);
    const bool with_u = kInputAxis && gu != nullptr;
    if (cull_) {  // the block's list, refreshed at xs by values() or inter_node()
      const auto bl = static_cast<std::size_t>(block(k, b));
      safety_.state_constraints_of(&list_[bl * nob_], list_n_[bl], xs, us, c_buf_.data(), gx_buf_.data(),
                                   with_u ? gu_buf_.data() : nullptr, &al_.lambda[o], near_);
    } else {
      safety_.state_constraints(xs, us, c_buf_.data(), gx_buf_.data(), with_u ? gu_buf_.data() : nullptr,
                                &al_.lambda[o], near_);
    }
    int n = 0;
    for_slots(k, b, [&](int j) {
      const double a = al_.weight(o + j, c_buf_[j]);
      const bool active = a > 0.0;
      // Near-active (0 <= c < near_): no gradient, but the curvature mu g g' of the term the step
      // would switch on (see docs/planner.md).
      if (!active && !(near_ > 0.0 && c_buf_[j] < near_)) return;
      if (n == 0) {
        gx.setZero();
        if (with_u) gu->setZero();
      }
      if (active) gx.noalias() -= a * gx_buf_[j];
      w[n] = al_.mu[o + j];
      G[n] = gx_buf_[j];
      if (with_u) {
        if (active) gu->noalias() -= a * gu_buf_[j];
        Gu[n] = gu_buf_[j];
      }
      ++n;
    });
    return n;
  }
  // e.lx += g, e.lxx += sum_i w_i G_i G_i' (a node block).
  static void add_node_terms(StageExpansion& e, const State& g, int n, const double* w, const State* G) {
    e.lx += g;
    for (int i = 0; i < n; ++i) e.lxx.noalias() += (w[i] * G[i]) * G[i].transpose();
  }

  void stage_expansion(int k, const State& x, const Input& u, StageExpansion& e) const override {
    const State dx = x - xf_;
    e.lx = dt_ * Q_.cwiseProduct(dx);
    e.lxx = (dt_ * Q_).asDiagonal();
    {
      Vec3 g;
      Mat3 H;
      huber(dx.head<3>(), Q_.head<3>(), hq_, &g, &H);
      e.lx.template head<3>() = dt_ * g;
      e.lxx.template topLeftCorner<3, 3>() = dt_ * H;
    }
    e.lu = dt_ * R_.cwiseProduct(u - ud_);
    e.luu = (dt_ * R_).asDiagonal();
    e.lux.setZero();
    if constexpr (kInputAxis) add_time_delay_jump(jump_w_, dt_, x, u, e);
    State g;
    const StageCache& s = values(k, x, u);
    // Blocks without an active or near-active constraint (cached values) contribute nothing.
    if (k > 0 && block_needed(k, 0)) {
      Input gu;
      const int n = block_terms(k, 0, x, &u, g, tw_.data(), tg_.data(), kInputAxis ? &gu : nullptr, tgu_.data());
      if (n > 0) add_node_terms(e, g, n, tw_.data(), tg_.data());
      if constexpr (kInputAxis) {
        if (n > 0) {
          e.lu += gu;
          for (int i = 0; i < n; ++i) {
            e.lux.noalias() += (tw_[i] * tgu_[i]) * tg_[i].transpose();
            e.luu.noalias() += (tw_[i] * tgu_[i]) * tgu_[i].transpose();
          }
        }
      }
    }
    // Inter-node blocks: their terms first, then the Jacobians of those states (one call), chained
    // rank one at a time: A' (w G G') A = w (A'G)(A'G)'.
    const State* sub = substeps_inactive(k, s) ? nullptr : inter_node(k);
    int nb = 0;
    for (int b = 1; sub && b < S_; ++b) {
      if (!block_needed(k, b)) continue;
      const int n = block_terms(k, b, sub[b], &u, sg_[nb], &tw_[nb * ns_], &tg_[nb * ns_],
                                kInputAxis ? &sgu_[nb] : nullptr, &tgu_[nb * ns_]);
      if (n == 0) continue;
      sel_theta_[nb] = theta_[b];
      sel_n_[nb] = n;
      ++nb;
    }
    if (nb > 0) {
      State next;
      StateMatrix Ad;
      InputMatrix Bd;
      model_.step_dense_jacobians(x, u, dt_, nb, sel_theta_.data(), next, Ad, Bd, sx_.data(), sA_.data(), sB_.data());
      for (int i = 0; i < nb; ++i) {
        const StateMatrix& As = sA_[i];
        const InputMatrix& Bs = sB_[i];
        e.lx.noalias() += As.transpose() * sg_[i];
        e.lu.noalias() += Bs.transpose() * sg_[i];
        if constexpr (kInputAxis) e.lu += sgu_[i];
        for (int t = 0; t < sel_n_[i]; ++t) {
          const State& G = tg_[i * ns_ + t];
          const State v = As.transpose() * G;
          Input r = Bs.transpose() * G;
          if constexpr (kInputAxis) r += tgu_[i * ns_ + t];
          const double w = tw_[i * ns_ + t];
          e.lxx.noalias() += (w * v) * v.transpose();
          e.lux.noalias() += (w * r) * v.transpose();
          e.luu.noalias() += (w * r) * r.transpose();
        }
      }
    }
    // The stage block (StageBlock<M>): gradients once, if any slot is active or near-active.
    const std::size_t o = off_input(k);
    bool any = false;
    for (int j = 0; j < nu_ && !any; ++j) {
      const double c = cval_[o + j];
      any = al_.weight(o + j, c) > 0.0 || (near_ > 0.0 && c < near_);
    }
    if (any) {
      State gx[Block::n];
      Input gu[Block::n];
      Block::gradients(safety_, x, u, gx, gu);
      for (int j = 0; j < nu_; ++j) {
        const double c = cval_[o + j];
        const double a = al_.weight(o + j, c);
        const double m = al_.mu[o + j];
        if (!Block::state_dependent(j)) {
          if (a <= 0.0) {
            if (near_ > 0.0 && c < near_) e.luu.noalias() += m * gu[j] * gu[j].transpose();
            continue;
          }
          e.lu.noalias() -= a * gu[j];
          e.luu.noalias() += m * gu[j] * gu[j].transpose();
          // Linear or concave input limits: their curvature term -a Hess(c) is positive
          // semi-definite and is kept (exact Hessian of phi), unlike the convex obstacle
          // constraints.
          e.luu.diagonal().noalias() += a * Block::curvature(safety_, j);
          continue;
        }
        // A function of x and u (the tension; the delivered force's limits): gradient and
        // Gauss-Newton curvature mu g g' in both.
        if (!(a > 0.0 || (near_ > 0.0 && c < near_))) continue;
        if (a > 0.0) {
          e.lx.noalias() -= a * gx[j];
          e.lu.noalias() -= a * gu[j];
        }
        e.lxx.noalias() += (m * gx[j]) * gx[j].transpose();
        e.lux.noalias() += (m * gu[j]) * gx[j].transpose();
        e.luu.noalias() += (m * gu[j]) * gu[j].transpose();
      }
    }
  }

  void terminal_expansion(const State& x, State& vx, StateMatrix& vxx) const override {
    vx = L_.cwiseProduct(x - xf_);
    vxx = L_.asDiagonal();
    {
      Vec3 g;
      Mat3 H;
      huber(x.head<3>() - xf_.head<3>(), L_.head<3>(), hl_, &g, &H);
      vx.head<3>() = g;
      vxx.topLeftCorner<3, 3>() = H;
    }
    values(N_, x, hover_);
    if (!block_needed(N_, 0)) return;
    State g;
    const int n = block_terms(N_, 0, x, nullptr, g, tw_.data(), tg_.data());
    if (n == 0) return;
    vx += g;
    for (int i = 0; i < n; ++i) vxx.noalias() += (tw_[i] * tg_[i]) * tg_[i].transpose();
  }

  // Visits every constraint value with its multiplier slot: f(c, offset).
  template <class F>
  void for_each(const std::vector<State>& x, const std::vector<Input>& u, F&& f) const {
    for (int k = 0; k <= N_; ++k) {
      const StageCache& s = values(k, x[k], k < N_ ? u[k] : hover_);
      if (k > 0)
        for (int j = 0; j < ns_; ++j) f(cval_[off(k, 0) + j], off(k, 0) + j);
      if (k == N_) break;
      if (substeps_inactive(k, s)) {  // certified: every constraint of these states is >= c_lower > 0
        for (std::size_t o = off(k, 1), o1 = off(k, S_); o < o1; ++o) f(s.c_lower, o);
      } else {
        inter_node(k);
        for (std::size_t o = off(k, 1), o1 = off(k, S_); o < o1; ++o) f(cval_[o], o);
      }
      for (int j = 0; j < nu_; ++j) f(cval_[off_input(k) + j], off_input(k) + j);
    }
  }

  // Multiplier and penalty update (Algorithm 1, lines 5-12); returns the max violation.
  double update(const std::vector<State>& x, const std::vector<Input>& u, double tol, double scale,
                double mu_max) {
    double viol = 0.0;
    for_each(x, u, [&](double c, std::size_t o) {
      viol = std::max(viol, -c);
      al_.update(o, c, tol, scale, mu_max);
    });
    refresh_bounds();
    return viol;
  }

  double violation(const std::vector<State>& x, const std::vector<Input>& u) const {
    double viol = 0.0;
    std::size_t worst = 0;
    for_each(x, u, [&](double c, std::size_t o) {
      if (-c > viol) { viol = -c; worst = o; }
    });
    if (debug_planner() && viol > 0)
      std::fprintf(stderr, "  worst: stage %zu slot %zu (ns %d S %d) lambda %.3g mu %.3g\n", worst / stride_,
                   worst % stride_, ns_, S_, al_.lambda[worst], al_.mu[worst]);
    worst_mu_ = viol > 0 ? al_.mu[worst] : 0.0;
    worst_stage_ = viol > 0 ? static_cast<int>(worst / stride_) : -1;
    return viol;
  }
  /// Penalty and stage of the most violated constraint at the last violation() (0, -1: none).
  double worst_penalty() const { return worst_mu_; }
  int worst_stage() const { return worst_stage_; }

  double tracking(const std::vector<State>& x, const std::vector<Input>& u) const {
    double J = 0.0;
    for (int k = 0; k < N_; ++k) J += quad_stage(x[k], u[k]);
    return J + quad_terminal(x[N_]);
  }

 private:
  const M& model_;
  const SafetyModel& safety_;
  Input hover_ = Input::Zero();  // the terminal node's stand-in input
  double near_ = 0.0;  // PlannerSettings::near_active
  int N_, ns_, nu_, S_ = 1, stride_ = 0;
  double dt_;
  State Q_, L_, xf_ = State::Zero();
  // Time-delay model: weight of |u_xy - x_F|^2 (PlannerSettings::time_delay_jump_weight).
  double jump_w_ = 0.0;
  double hq_ = 0.0, hl_ = 0.0;  // Huber thresholds of the position terms (weighted norm), 0: none
  Input R_, ud_ = Input::Zero();
  solver::AlMultipliers al_;  // multipliers and penalties, slot layout off()/off_input()
  mutable std::vector<double> c_buf_;
  mutable std::vector<State> gx_buf_;
  mutable std::vector<Input> gu_buf_, sgu_, tgu_;  // input parts (input-dependent vehicle axis)
  // Inter-node states of stage k (S slots per stage) and the end of its step (see inter_node()).
  mutable std::vector<State> sub_, sub_next_;
  std::vector<double> theta_;  // b / S, b = 0..S-1: the inter-node fractions of a step
  // Expansion scratch: per selected inter-node block i its fraction, term count, gradient, state
  // and Jacobians; per term its weight and gradient (ns_ slots per block).
  mutable std::vector<double> sel_theta_, tw_;
  mutable std::vector<int> sel_n_;
  mutable std::vector<State> sg_, sx_, tg_;
  mutable std::vector<StateMatrix> sA_;
  mutable std::vector<InputMatrix> sB_;
  mutable std::vector<StageCache> cache_;  // per stage k = 0..N, see values()
  mutable std::vector<double> cval_;       // constraint values, multiplier layout
  std::vector<double> suffix_lb_;  // suffix_lower_bound(k), refreshed by refresh_bounds()
  mutable double worst_mu_ = 0.0;  // see worst_penalty()
  // Culling per stage (see state_values()): per state block its sorted list (nob_ slots each),
  // their count and whether its multipliers must be scanned; scratch.
  int nob_ = 0;
  bool cull_ = false;
  double far_ = 1.0;  // the stand-in value of an unlisted slot (> near_active)
  mutable std::vector<int> list_, list_n_, tmp_, cert_ids_;
  mutable std::vector<char> scan_;
  mutable int worst_stage_ = -1;
};

namespace {
// The scenario's settings are checked by their table; `horizon` (> 0) replaces the scenario's
// receding horizon when plan_to_goal grows it to the task (up to max_duration / dt, beyond the
// range a scenario may give: the property harness found plans answering exit 2 after the table
// took over the checks).
PlannerSettings checked(const PlannerSettings& s, int horizon) {
  settings::validate(s);
  PlannerSettings out = s;
  if (horizon > 0) {
    SLUNG_ASSERT(horizon >= 2);
    out.horizon = horizon;
  }
  return out;
}
}  // namespace

template <class M>
BasicPlanner<M>::BasicPlanner(const Scenario& sc, int horizon)
    : settings_(checked(checked_for_model<M>(sc, sc.planner.dt, settings::key_of(&PlannerSettings::dt)).planner,
                        horizon)),
      model_(M::from(sc)),
      axis_(model_),
      safety_(sc, settings_, &axis_),
      cost_(std::make_unique<AlCost>(model_, safety_, settings_, settings_.horizon)),
      ilqr_(model_, settings_.horizon) {}

template <class M>
BasicPlanner<M>::~BasicPlanner() = default;

template <class M>
const typename BasicPlanner<M>::Cost& BasicPlanner<M>::trajectory_cost() const {
  return *cost_;
}

template <class M>
double BasicPlanner<M>::max_violation(const std::vector<State>& x, const std::vector<Input>& u) const {
  cost_->reset_cache();  // the safety model may have changed since the values were cached
  return cost_->violation(x, u);
}

template <class M>
Plan BasicPlanner<M>::plan(const State& x0, const Vec3& goal_load, double t0, const Plan* warm) {
  const auto start = Clock::now();
  const int N = settings_.horizon;
  const double dt = settings_.dt;
  const State xf = model_.rest_state(goal_load);
  cost_->set_goal(xf, model_.hover_input());
  cost_->reset_cache();

  // Initial guess: the previous plan shifted in time (inputs and multipliers), else hover.
  auto& lam = cost_->lambda();
  auto& mu = cost_->mu();
  const int stride = cost_->stride();
  const bool warm_started = warm && warm->valid() && static_cast<int>(warm->u.size()) == N;
  if (warm_started) {
    const int shift = std::max(0, static_cast<int>(std::lround((t0 - warm->t0) / dt)));
    for (int k = 0; k < N; ++k) ilqr_.u_[k] = warm->u[std::min(k + shift, N - 1)];
    // Multipliers and penalties are shifted with the inputs (keeping the pair consistent: a small
    // penalty with a large multiplier would make inactive constraints push).
    if (warm->multipliers.size() == lam.size() && warm->penalties.size() == mu.size()) {
      for (int k = 0; k <= N; ++k) {
        const int src = std::min(k + shift, N);
        for (int j = 0; j < stride; ++j) {
          lam[k * stride + j] = warm->multipliers[src * stride + j];
          mu[k * stride + j] = warm->penalties[src * stride + j];
        }
      }
      // The node constraints of x_0 (fixed) are never evaluated: no multiplier there.
      for (int j = 0; j < safety_.num_state(); ++j) lam[j] = 0.0;
    } else {
      cost_->reset_multipliers(settings_);
    }
  } else {
    for (int k = 0; k < N; ++k) ilqr_.u_[k] = model_.hover_input();
    cost_->reset_multipliers(settings_);
  }
  cost_->refresh_bounds();
  IlqrOptions opt;
  opt.rel_tol = settings_.inner_tol;
  opt.short_step_factor = 10.0;
  if (settings_.time_budget_s > 0)
    opt.deadline = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(settings_.time_budget_s));
  const bool command_limited = command_deadline() < opt.deadline;  // --time-limit comes first
  if (command_limited) opt.deadline = command_deadline();
  Plan out;
  out.dt = dt;
  out.t0 = t0;
  PlanInfo& info = out.info;
  double viol = 0.0;
  bool inner_converged = false, inner_stalled = false;
  int total = 0;
  double prev_viol = std::numeric_limits<double>::infinity();
  for (int outer = 0; outer < settings_.max_outer_iter; ++outer) {
    opt.max_iter = std::min(settings_.max_inner_iter, settings_.max_total_iter - total);
    if (opt.max_iter <= 0) break;
    const IlqrInfo ii = ilqr_.solve(x0, N, dt, *cost_, opt);
    total += ii.iterations;
    info.outer_iterations = outer + 1;
    if (ii.numerical_error) {
      info.status = Status::NumericalError;
      info.message = "iLQR produced a non-finite cost or could not regularize the backward pass";
      break;
    }
    inner_converged = ii.converged;
    inner_stalled = ii.stalled;
    viol = cost_->violation(ilqr_.x_, ilqr_.u_);
    if (debug_planner())
      std::fprintf(stderr, "outer %d: inner %d conv %d stall %d cost %.2f viol %.4g t %.2f ms\n", outer, ii.iterations,
                   int(ii.converged), int(ii.stalled), ii.cost, viol, ms_since(start));
    if (viol <= settings_.constraint_tol && inner_converged) break;
    if (ii.hit_deadline) break;
    // Penalties grow only when the violation did not shrink enough since the last update (the
    // classic rule): growing them every time makes the inner problems ill-conditioned.
    const double scale = (viol > 0.5 * prev_viol) ? settings_.penalty_scale : 1.0;
    prev_viol = viol;
    cost_->update(ilqr_.x_, ilqr_.u_, settings_.constraint_tol, scale, settings_.penalty_max);
  }
  info.iterations = total;
  out.multipliers = lam;
  out.penalties = mu;
  out.x.assign(ilqr_.x_.begin(), ilqr_.x_.begin() + N + 1);
  out.u.assign(ilqr_.u_.begin(), ilqr_.u_.begin() + N);
  viol = cost_->violation(out.x, out.u);
  info.max_violation = viol;
  info.cost = cost_->tracking(out.x, out.u);
  bool finite = true;
  for (const auto& x : out.x) finite = finite && x.allFinite();
  if (!finite) info.status = Status::NumericalError;
  if (info.status != Status::NumericalError) {
    const bool feasible = viol <= settings_.constraint_tol;
    const bool timed_out = Clock::now() > opt.deadline;
    const bool capped = cost_->worst_penalty() >= settings_.penalty_max;
    if (feasible && inner_converged) {
      info.status = Status::Solved;
      info.message = "converged; all constraints satisfied";
    } else if (timed_out && command_limited) {
      info.status = Status::TimeLimit;
      info.message = fmt::format("the command's time limit ({} s, --time-limit) was reached while planning; max violation {:.3g}{}",
                                 command_time_limit(), viol, feasible ? " (feasible)" : "");
    } else if (timed_out) {
      info.status = Status::TimeLimit;
      info.message = fmt::format("time budget {:.0f} ms exhausted; max violation {:.3g}{}",
                                 1e3 * settings_.time_budget_s, viol, feasible ? " (feasible)" : "");
    } else if (feasible && inner_stalled) {
      info.status = Status::Stalled;
      info.message = fmt::format(
          "stalled: no descent step at maximum regularization and not a stationary point (feasible, violation "
          "{:.3g}, after {} outer / {} inner iterations)",
          viol, info.outer_iterations, total);
    } else if (feasible) {
      info.status = Status::MaxIterations;
      info.message = fmt::format("iteration budget exhausted with a feasible trajectory (violation {:.3g})", viol);
    } else if (capped) {
      info.status = Status::Infeasible;
      info.message = fmt::format(
          "infeasible: constraints violated by {:.3g} (stage {}, t = {:.2f} s) with the penalties at their cap {:.3g}, "
          "after {} outer / {} inner iterations",
          viol, cost_->worst_stage(), t0 + dt * cost_->worst_stage(), settings_.penalty_max, info.outer_iterations,
          total);
    } else {
      info.status = Status::MaxIterations;
      info.message = fmt::format(
          "iteration budget exhausted: constraints still violated by {:.3g} (stage {}, t = {:.2f} s; penalty {:.3g}, "
          "below its cap) after {} outer / {} inner iterations",
          viol, cost_->worst_stage(), t0 + dt * cost_->worst_stage(), cost_->worst_penalty(), info.outer_iterations,
          total);
    }
  } else if (info.message.empty()) {
    info.message = "non-finite state in the planned trajectory";
  }
  info.solve_ms = ms_since(start);
  return out;
}

template class BasicPlanner<model::SlungFirstOrder>;
template class BasicPlanner<model::SlungTimeDelay>;

}  // namespace slung::plan

namespace slung::plan {

int rest_index(const std::vector<State>& x, const Vec3& goal_load, double position_tol, double speed_tol) {
  int k = -1;
  for (int i = static_cast<int>(x.size()) - 1; i >= 0; --i) {
    const State& s = x[static_cast<std::size_t>(i)];
    const bool rest = (s.segment<3>(Idx::xL) - goal_load).norm() <= position_tol &&
                      s.segment<3>(Idx::vL).norm() <= speed_tol &&
                      model::SlungFirstOrder::vehicle_velocity(s).norm() <= speed_tol;
    if (!rest) break;
    k = i;
  }
  return k;
}

namespace {
// End-of-plan residual in one number: distance [m] plus speed [m/s] x 1 s.
double end_residual(const State& s, const Vec3& goal) {
  return (s.segment<3>(Idx::xL) - goal).norm() +
         std::max(s.segment<3>(Idx::vL).norm(), model::SlungFirstOrder::vehicle_velocity(s).norm());
}
}  // namespace

template <class M>
Plan plan_to_goal(const Scenario& sc_in, const State& x0, const Vec3& goal_load) {
  const auto start = Clock::now();
  const PlannerSettings& ps = sc_in.planner;
  const double dt = ps.dt;
  const int n_max = std::max(ps.horizon, static_cast<int>(std::floor(ps.max_duration / dt + 1e-9)));
  // First horizon: the receding one, or 4 s + 1 s per sqrt(m) of the move if longer (measured on
  // the generated families: docs/planner.md).
  const double d = (goal_load - x0.segment<3>(Idx::xL)).norm();
  int N = std::clamp(static_cast<int>(std::ceil((4.0 + std::sqrt(d)) / dt)), ps.horizon, n_max);
  Plan best, warm, prev_solved;
  std::vector<State> best_fine, prev_fine;  // fine_nodes() of best and prev_solved
  double prev_residual = std::numeric_limits<double>::infinity();
  int attempts = 0, iterations = 0;
  bool grow_failed = false;
  // One solve at horizon n (from `w` if given), resuming an exhausted iteration budget where it
  // stopped (inputs, multipliers and penalties), twice at most.
  auto solve = [&](int n, const Plan* w) {
    BasicPlanner<M> planner(sc_in, n);
    planner.set_time_budget(0.0);
    Plan p = planner.plan(x0, goal_load, 0.0, w);
    ++attempts;
    iterations += p.info.iterations;
    for (int resume = 0; resume < 2 && p.info.status == Status::MaxIterations &&
                         p.info.max_violation < 100.0 * ps.constraint_tol;
         ++resume) {
      Plan q = planner.plan(x0, goal_load, 0.0, &p);
      ++attempts;
      iterations += q.info.iterations;
      p = std::move(q);
    }
    return p;
  };
  const M mdl = M::from(sc_in);
  // The states at the nodes of the inputs integrated with RK4 at 0.01 s (as control::make_reference).
  auto fine_nodes = [&](const Plan& p) {
    const int sub = std::max(1, static_cast<int>(std::lround(dt / 0.01)));
    const double h = dt / sub;
    std::vector<State> nodes(p.u.size() + 1);
    State x = p.x.front(), xn;
    nodes[0] = x;
    for (std::size_t k2 = 0; k2 < p.u.size(); ++k2) {
      for (int j = 0; j < sub; ++j) {
        mdl.step(x, p.u[k2], h, xn);
        x = xn;
      }
      nodes[k2 + 1] = x;
    }
    return nodes;
  };
  for (;;) {
    Plan p = solve(N, warm.valid() ? &warm : nullptr);
    if (command_deadline_passed() && p.info.status != Status::Solved) {  // --time-limit: the best so far
      if (prev_solved.valid()) {
        best = std::move(prev_solved);
        best_fine = std::move(prev_fine);
      } else {
        best = std::move(p);
        best_fine = fine_nodes(best);
      }
      best.info.status = Status::TimeLimit;
      best.info.message = fmt::format("the command's time limit ({} s, --time-limit) was reached while planning",
                                      command_time_limit());
      break;
    }
    // The first solve from hover can fail far from feasible (the straight rollout through an
    // obstacle's core, where the penalties then blow up): start again with the first second's
    // setpoints tilted to one side of the straight line, then to the other (docs/planner.md).
    if (!warm.valid() && !prev_solved.valid() && p.info.status != Status::Solved &&
        p.info.max_violation > 10.0 * ps.constraint_tol) {
      const Vec3 dir = goal_load - x0.segment<3>(Idx::xL);
      Vec3 side(-dir.y(), dir.x(), 0.0);
      if (side.norm() < 1e-9) side = Vec3::UnitY();
      side.normalize();
      for (const double sign : {1.0, -1.0}) {
        Plan guess;
        guess.dt = dt;
        guess.x.assign(1, x0);
        guess.u.assign(static_cast<std::size_t>(N), mdl.hover_input());
        const int n_side = std::min(N, static_cast<int>(std::lround(1.0 / dt)));
        // Tilt 0.15 rad towards sign * side.
        for (int k2 = 0; k2 < n_side; ++k2)
          guess.u[static_cast<std::size_t>(k2)] = mdl.tilted_hover(0.15 * sign * side.x(), 0.15 * sign * side.y());
        Plan q = solve(N, &guess);
        if (q.info.status == Status::Solved) {
          p = std::move(q);
          break;
        }
      }
    }
    // A grown horizon that does not converge from the shorter plan is tried cold once; if that
    // fails too, the shorter (converged, feasible) plan is the answer: goal_not_reached.
    if (p.info.status != Status::Solved && warm.valid()) {
      Plan c = solve(N, nullptr);
      if (c.info.status == Status::Solved) p = std::move(c);
    }
    if (p.info.status != Status::Solved && prev_solved.valid()) {
      best = std::move(prev_solved);
      best_fine = std::move(prev_fine);
      grow_failed = true;
      break;
    }
    std::vector<State> fine = fine_nodes(p);
    const double residual = end_residual(fine.back(), goal_load);
    // Rest is judged on the trajectory `slung plan` writes: the inputs re-integrated at 0.01 s
    // (control::make_reference), which drifts from the 0.05 s nodes on long, fast plans (a 10.8 m
    // move ended at 0.063 m/s there while its nodes were at rest), at 0.9 x the tolerances.
    const int k = rest_index(fine, goal_load, 0.9 * ps.goal_tolerance, 0.9 * ps.goal_speed_tolerance);
    const bool usable = p.info.status == Status::Solved;
    best = std::move(p);
    best_fine = std::move(fine);
    if (k >= 0 || !usable || N >= n_max || residual > 0.7 * prev_residual) {
      if (k >= 1) {  // cut the hover tail: the plan ends at its first node of rest
        best.x.resize(static_cast<std::size_t>(k) + 1);
        best.u.resize(static_cast<std::size_t>(k));
        best_fine.resize(static_cast<std::size_t>(k) + 1);
        best.multipliers.clear();  // no longer aligned with a receding horizon
        best.penalties.clear();
      }
      break;
    }
    prev_residual = residual;
    // Grow the horizon by half; the new solve starts from this plan: its inputs (hover after their
    // end), its multipliers and penalties (zero multipliers and the last stage's penalties after).
    const int n_old = N;
    N = std::min(n_max, static_cast<int>(std::ceil(1.5 * N)));
    warm = Plan{};
    warm.dt = dt;
    warm.u = best.u;
    warm.u.resize(static_cast<std::size_t>(N), mdl.hover_input());
    warm.x.assign(1, x0);
    const std::size_t stride = best.multipliers.size() / static_cast<std::size_t>(n_old + 1);
    if (stride > 0 && best.penalties.size() == best.multipliers.size()) {
      const std::size_t keep = stride * static_cast<std::size_t>(n_old);
      warm.multipliers.assign(best.multipliers.begin(), best.multipliers.begin() + static_cast<std::ptrdiff_t>(keep));
      warm.penalties.assign(best.penalties.begin(), best.penalties.begin() + static_cast<std::ptrdiff_t>(keep));
      warm.multipliers.resize(stride * static_cast<std::size_t>(N + 1), 0.0);
      for (int k2 = n_old; k2 <= N; ++k2)
        for (std::size_t j = 0; j < stride; ++j) warm.penalties.push_back(best.penalties[keep - stride + j]);
    }
    prev_solved = std::move(best);
    prev_fine = std::move(best_fine);
  }
  PlanInfo& info = best.info;
  info.attempts = attempts;
  info.iterations = iterations;
  const State end = best_fine.back();  // where the written trajectory ends
  info.final_distance = (end.segment<3>(Idx::xL) - goal_load).norm();
  info.final_speed = std::max(end.segment<3>(Idx::vL).norm(), model::SlungFirstOrder::vehicle_velocity(end).norm());
  const bool at_rest = info.final_distance <= ps.goal_tolerance && info.final_speed <= ps.goal_speed_tolerance;
  const double duration = dt * static_cast<double>(best.u.size());
  if (info.status == Status::Solved) {
    if (at_rest) {
      info.message = fmt::format("converged; all constraints satisfied; at rest at the goal after {:.2f} s", duration);
    } else {
      info.status = Status::GoalNotReached;
      info.message = fmt::format(
          "the plan ends {:.3f} m from the goal at {:.3f} m/s after {:.2f} s (tolerances {} m, {} m/s; {} solves{})",
          info.final_distance, info.final_speed, duration, ps.goal_tolerance, ps.goal_speed_tolerance, attempts,
          grow_failed                              ? ", a longer horizon did not converge"
          : static_cast<int>(best.u.size()) >= n_max ? ", horizon at planner.max_duration"
                                                     : ", a longer horizon no longer brought it closer");
    }
  }
  info.solve_ms = ms_since(start);
  return best;
}

template Plan plan_to_goal<model::SlungFirstOrder>(const Scenario&, const State&, const Vec3&);
template Plan plan_to_goal<model::SlungTimeDelay>(const Scenario&, const State&, const Vec3&);

}  // namespace slung::plan
