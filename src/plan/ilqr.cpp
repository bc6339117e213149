// The one instantiation of the iLQR solver for the first-order model (slung/plan/ilqr.hpp).
#include "slung/plan/ilqr.hpp"

#include "slung/solver/ilqr_impl.hpp"

template class slung::solver::Ilqr<slung::model::SlungFirstOrder>;
