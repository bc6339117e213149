#pragma once
// SLQ model predictive controller, seed Section 2.3, Algorithms 2 and 3: adaptive horizon,
// geometric nominal controller for the first solve, warm start afterwards. After construction,
// step() allocates no heap memory (tests/unit/control/mpc_test.cpp proves it).
#include <memory>

#include "slung/control/geometric.hpp"
#include "slung/control/reference.hpp"
#include "slung/core/scenario.hpp"
#include "slung/plan/ilqr.hpp"

namespace slung::control {

/// Outcome of one MPC step (counted in `slung simulate`'s metrics, `mpc_status`).
enum class MpcStatus {
  Converged,       // SLQ met stop_tol within max_iter iterations
  IterationLimit,  // max_iter iterations done (the real-time design: a few warm iterations per tick)
  Stalled,         // no descent step at maximum regularization, not a stationary point
  Fallback,        // SLQ failed (non-finite); the geometric controller's input was used
};
const char* to_string(MpcStatus s);

struct MpcStepInfo {
  int horizon = 0;        // H of Algorithm 3 (steps of ControllerSettings::dt)
  int iterations = 0;
  double cost = 0.0;
  bool warm = false;
  bool fallback = false;  // SLQ failed; the geometric controller's input was used
  MpcStatus status = MpcStatus::IterationLimit;
  bool tension_floor = false;  // the thrust was raised to keep the cable tension >= the margin
};

/// The saturating low-level interface of the MPC's output, per model: the minimum cable tension
/// (the thrust it needs at the state x the input acts on), the thrust range and the tilt cone
/// (plan::tilt_setpoint_limit). Returns whether the tension floor raised the thrust.
struct InputLimits {
  double f_min = 0.0, f_max = 0.0, max_tilt = 0.6, tension_min = 0.0, m_vehicle = 0.0, m_load = 0.0;
};
/// The MPC for a planning model M (Mpc: first-order, TimeDelayMpc: time-delay). The model-specific
/// parts are its weights (controller.q_diag... / time_delay_q_diag...), the nominal input from
/// the geometric controller's force (M::input_for_force) and the input limits (limit_input).
template <class M>
class BasicMpc {
 public:
  using Model = M;
  explicit BasicMpc(const Scenario& sc);  // allocates all workspaces
  ~BasicMpc();

  /// The reference (not copied: must outlive its use). Changing it keeps the warm start.
  void set_reference(const Reference* ref) { ref_ = ref; }
  void set_goal(const Vec3& goal_load) { goal_ = goal_load; }
  void reset() { have_prev_ = false; hist_n_ = 0; }

  /// Computes the input to apply at time t from the measured state x. No heap allocation.
  model::Input step(double t, const model::State& x, MpcStepInfo* info = nullptr);

  const M& model() const { return model_; }
  const ControllerSettings& settings() const { return s_; }

 private:
  class TrackingCost;
  ControllerSettings s_;
  M model_;
  GeometricController nominal_;
  std::unique_ptr<TrackingCost> cost_;
  solver::Ilqr<M> slq_;
  const Reference* ref_ = nullptr;
  Vec3 goal_ = Vec3::Zero();
  bool have_prev_ = false;
  double t_prev_ = 0.0;
  int h_prev_ = 0;
  std::vector<model::Input> u_prev_;
  InputLimits limits_;
  // Commanded inputs (time, input) for the delay compensation, a fixed ring buffer.
  static constexpr int kHistory = 64;
  double hist_t_[kHistory] = {};
  model::Input hist_u_[kHistory];
  int hist_n_ = 0, hist_head_ = 0;
  model::Input commanded_at(double t) const;
};

using Mpc = BasicMpc<model::SlungFirstOrder>;
using TimeDelayMpc = BasicMpc<model::SlungTimeDelay>;
extern template class BasicMpc<model::SlungFirstOrder>;
extern template class BasicMpc<model::SlungTimeDelay>;

bool limit_input(const model::SlungFirstOrder& m, const InputLimits& lim, const model::State& x, model::Input& u);
/// Time-delay model: the force vector's z component within [f_min, f_max] and raised for the
/// tension (the delivered force's tension is affine in it), |u| <= f_max and the tilt cone by
/// scaling the horizontal components.
bool limit_input(const model::SlungTimeDelay& m, const InputLimits& lim, const model::State& x, model::Input& u);

}  // namespace slung::control
