#pragma once
// The iLQR / SLQ solver (slung/solver/ilqr.hpp) for the 14-state first-order model, under the
// names the planner and the MPC use. Instantiated once, in src/plan/ilqr.cpp.
#include "slung/model/first_order.hpp"
#include "slung/solver/ilqr.hpp"

namespace slung::plan {

using model::Input;
using model::InputMatrix;
using model::State;
using model::StateMatrix;
using InputStateMatrix = model::SlungFirstOrder::InputStateMatrix;
using InputSquare = model::SlungFirstOrder::InputSquare;

using Ilqr = solver::Ilqr<model::SlungFirstOrder>;
using TrajectoryCost = solver::TrajectoryCost<model::SlungFirstOrder>;
using StageExpansion = solver::StageExpansion<model::SlungFirstOrder>;
using solver::IlqrInfo;
using solver::IlqrOptions;

}  // namespace slung::plan

extern template class slung::solver::Ilqr<slung::model::SlungFirstOrder>;
