#pragma once
// A trajectory to track: model states and inputs sampled uniformly from t0 with step dt.
#include <vector>

#include "slung/model/first_order.hpp"

namespace slung::control {

struct Reference {
  double t0 = 0.0;                  // [s]
  double dt = 0.01;                 // [s]
  std::vector<model::State> x;
  std::vector<model::Input> u;      // same length as x (last input repeated)
  bool empty() const { return x.empty(); }
  double t_end() const { return t0 + dt * static_cast<double>(x.size() - 1); }
  /// Linear interpolation, clamped to the ends. No allocation.
  void sample(double t, model::State& xs, model::Input& us) const;
};

}  // namespace slung::control

#include "slung/plan/planner.hpp"

namespace slung::control {

/// Dense reference of a plan: its inputs (zero-order hold over plan.dt) integrated by the model with
/// RK4 substeps of `dt` (plan.dt must be a multiple of dt). These are states of the model, not
/// interpolated positions. The inputs are repeated to the same length as the states.
/// M: the plan's model (model::SlungFirstOrder or model::SlungTimeDelay).
template <class M>
Reference make_reference(const M& m, const plan::Plan& plan, double dt = 0.01);
/// Same, into an existing reference (reuses its buffers).
template <class M>
void make_reference(const M& m, const plan::Plan& plan, double dt, Reference& out);

}  // namespace slung::control
