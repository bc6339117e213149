// The instantiations of the iLQR solver for the two planning models (slung/plan/ilqr.hpp).
#include "slung/plan/ilqr.hpp"

#include "slung/solver/ilqr_impl.hpp"

template class slung::solver::Ilqr<slung::model::SlungFirstOrder>;
template class slung::solver::Ilqr<slung::model::SlungTimeDelay>;
