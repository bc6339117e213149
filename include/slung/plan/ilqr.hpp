#pragma once
// The iLQR / SLQ solver (slung/solver/ilqr.hpp) for the two planning models, under the names the
// planner and the MPC use. Both models have 14 states and 3 inputs, so they share the State and
// Input types (their meaning differs in the last two state entries and in the input:
// slung/model/first_order.hpp, slung/model/time_delay.hpp). Instantiated once, in src/plan/ilqr.cpp.
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/solver/ilqr.hpp"

namespace slung::plan {

using model::Input;
using model::InputMatrix;
using model::State;
using model::StateMatrix;
using InputStateMatrix = model::SlungFirstOrder::InputStateMatrix;
using InputSquare = model::SlungFirstOrder::InputSquare;
static_assert(std::is_same_v<model::TimeDelayState, State> && std::is_same_v<model::TimeDelayInput, Input>);

using Ilqr = solver::Ilqr<model::SlungFirstOrder>;
using TrajectoryCost = solver::TrajectoryCost<model::SlungFirstOrder>;
using StageExpansion = solver::StageExpansion<model::SlungFirstOrder>;
using solver::IlqrInfo;
using solver::IlqrOptions;

}  // namespace slung::plan

extern template class slung::solver::Ilqr<slung::model::SlungFirstOrder>;
extern template class slung::solver::Ilqr<slung::model::SlungTimeDelay>;
