// Clarabel front end: see include/slung/team/convex.hpp. The solver lives in the Rust crate
// rust/slung_clarabel (C ABI declared below, must match src/lib.rs there).
#include "slung/team/convex.hpp"
#include "slung/core/timing.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"

// The bridge reads ConvexSettings::cancel as a Rust AtomicI32 (same size and representation).
static_assert(sizeof(std::atomic<int>) == sizeof(std::int32_t) && std::atomic<int>::is_always_lock_free);

extern "C" {
struct SlungClarabelSettings {
  std::uint32_t max_iter;
  double time_limit;
  double tol_gap_abs;
  double tol_gap_rel;
  double tol_feas;
  double tol_infeas_abs;
  double tol_infeas_rel;
  int verbose;
  int equilibrate;
  int presolve;
  std::uint32_t refine_max_iter;
  double refine_reltol;
  const std::atomic<int>* cancel;
};
struct SlungClarabelInfo {
  std::uint32_t status;
  std::uint32_t iterations;
  double obj_val;
  double solve_time;
  double r_prim;
  double r_dual;
};
int slung_clarabel_solve(std::size_t n, std::size_t m, const std::size_t* p_colptr, const std::size_t* p_rowval,
                         const double* p_nzval, const double* q, const std::size_t* a_colptr,
                         const std::size_t* a_rowval, const double* a_nzval, const double* b, std::size_t n_cones,
                         const std::uint32_t* cone_types, const std::size_t* cone_dims,
                         const SlungClarabelSettings* settings, double* x_out, double* z_out, double* s_out,
                         SlungClarabelInfo* info_out);
const char* slung_clarabel_version();
}

namespace slung::team {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

void check_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw InvalidInput(what, "value is not finite");
}

void check_var(int i, int n, const char* what) {
  if (i < 0 || i >= n) throw InvalidInput(what, fmt::format("variable index {} outside [0, {})", i, n));
}

struct Csc {
  std::vector<std::size_t> colptr, rowval;
  std::vector<double> nzval;
};

Csc to_csc(const SpMat& M_in) {
  SpMat M = M_in;
  M.makeCompressed();
  Csc c;
  c.colptr.assign(M.outerIndexPtr(), M.outerIndexPtr() + M.cols() + 1);
  c.rowval.assign(M.innerIndexPtr(), M.innerIndexPtr() + M.nonZeros());
  c.nzval.assign(M.valuePtr(), M.valuePtr() + M.nonZeros());
  if (c.colptr.empty()) c.colptr.assign(1, 0);
  return c;
}

}  // namespace

ConvexProblem::ConvexProblem(int num_variables) : n_(num_variables), q_(Eigen::VectorXd::Zero(num_variables)) {
  if (num_variables <= 0) throw InvalidInput("convex.num_variables", fmt::format("must be > 0, got {}", num_variables));
}

void ConvexProblem::add_hessian_entry(int i, int j, double v) {
  check_var(i, n_, "convex.hessian.row");
  check_var(j, n_, "convex.hessian.col");
  check_finite(v, "convex.hessian");
  if (v == 0.0) return;
  // P(i,j) += v and P(j,i) += v: the upper-triangle entry (min, max) receives v (i != j) or v.
  p_.emplace_back(std::min(i, j), std::max(i, j), v);
}

void ConvexProblem::add_hessian(const SpMat& H, int offset, double scale) {
  if (H.rows() != H.cols()) throw InvalidInput("convex.hessian", "matrix is not square");
  if (offset < 0 || offset + H.rows() > n_) throw InvalidInput("convex.hessian", "block exceeds the variables");
  for (int k = 0; k < H.outerSize(); ++k)
    for (SpMat::InnerIterator it(H, k); it; ++it) {
      if (it.row() > it.col()) continue;  // symmetric input: upper triangle carries everything
      check_finite(it.value(), "convex.hessian");
      p_.emplace_back(offset + it.row(), offset + it.col(), scale * it.value());
    }
}

void ConvexProblem::add_hessian(const Eigen::MatrixXd& H, int offset, double scale) {
  add_hessian(SpMat(H.sparseView()), offset, scale);
}

void ConvexProblem::add_linear(int i, double v) {
  check_var(i, n_, "convex.linear");
  check_finite(v, "convex.linear");
  q_(i) += v;
}

void ConvexProblem::add_linear(const Eigen::VectorXd& g, int offset) {
  if (offset < 0 || offset + g.size() > n_) throw InvalidInput("convex.linear", "block exceeds the variables");
  if (!g.allFinite()) throw InvalidInput("convex.linear", "value is not finite");
  q_.segment(offset, g.size()) += g;
}

int ConvexProblem::push_rows(ConeKind kind, const SpMat& A, const Eigen::VectorXd& b, int offset) {
  if (A.rows() != b.size())
    throw InvalidInput("convex.constraint", fmt::format("A has {} rows but b has {}", A.rows(), b.size()));
  if (offset < 0 || offset + A.cols() > n_) throw InvalidInput("convex.constraint", "columns exceed the variables");
  if (!b.allFinite()) throw InvalidInput("convex.constraint.b", "value is not finite");
  const int first = m_;
  const int rows = static_cast<int>(A.rows());
  if (rows == 0) return first;
  for (int k = 0; k < A.outerSize(); ++k)
    for (SpMat::InnerIterator it(A, k); it; ++it) {
      check_finite(it.value(), "convex.constraint.A");
      a_.emplace_back(first + it.row(), offset + it.col(), it.value());
    }
  for (int r = 0; r < rows; ++r) b_.push_back(b(r));
  m_ += rows;
  if (kind != ConeKind::SecondOrder && !cones_.empty() && cones_.back().kind == kind)
    cones_.back().dim += rows;
  else
    cones_.push_back({kind, rows});
  return first;
}

int ConvexProblem::add_equalities(const SpMat& A, const Eigen::VectorXd& b, int offset) {
  return push_rows(ConeKind::Zero, A, b, offset);
}
int ConvexProblem::add_equalities(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset) {
  return push_rows(ConeKind::Zero, SpMat(A.sparseView()), b, offset);
}
int ConvexProblem::add_inequalities(const SpMat& A, const Eigen::VectorXd& b, int offset) {
  return push_rows(ConeKind::Nonnegative, A, b, offset);
}
int ConvexProblem::add_inequalities(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset) {
  return push_rows(ConeKind::Nonnegative, SpMat(A.sparseView()), b, offset);
}

int ConvexProblem::add_bounds(int i, double lo, double hi) {
  check_var(i, n_, "convex.bounds");
  if (std::isnan(lo) || std::isnan(hi)) throw InvalidInput("convex.bounds", "NaN bound");
  if (lo > hi) throw InvalidInput("convex.bounds", fmt::format("lower {} > upper {}", lo, hi));
  return add_range({{i, 1.0}}, lo, hi);
}

int ConvexProblem::add_range(const std::vector<std::pair<int, double>>& row, double lo, double hi) {
  if (std::isnan(lo) || std::isnan(hi)) throw InvalidInput("convex.range", "NaN bound");
  const bool has_hi = std::isfinite(hi), has_lo = std::isfinite(lo);
  const int nrows = (has_hi ? 1 : 0) + (has_lo ? 1 : 0);
  SpMat A(nrows, n_);
  Eigen::VectorXd b(nrows);
  std::vector<Eigen::Triplet<double>> t;
  int r = 0;
  if (has_hi) {
    for (auto [i, v] : row) { check_var(i, n_, "convex.range"); t.emplace_back(r, i, v); }
    b(r++) = hi;
  }
  if (has_lo) {
    for (auto [i, v] : row) { check_var(i, n_, "convex.range"); t.emplace_back(r, i, -v); }
    b(r++) = -lo;
  }
  A.setFromTriplets(t.begin(), t.end());
  return push_rows(ConeKind::Nonnegative, A, b, 0);
}

int ConvexProblem::add_second_order_cone(const SpMat& A, const Eigen::VectorXd& b, int offset) {
  if (A.rows() < 1) throw InvalidInput("convex.soc", "a second-order cone needs at least one row");
  return push_rows(ConeKind::SecondOrder, A, b, offset);
}
int ConvexProblem::add_second_order_cone(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset) {
  return add_second_order_cone(SpMat(A.sparseView()), b, offset);
}

int ConvexProblem::add_norm_constraint(const Eigen::MatrixXd& F, const Eigen::VectorXd& g, const Eigen::VectorXd& c,
                                       double d, int offset) {
  if (F.rows() != g.size() || F.cols() != c.size())
    throw InvalidInput("convex.norm_constraint", "F, g and c sizes do not match");
  // s = [c'x + d; F x + g] in SOC  <=>  A = -[c'; F], b = [d; g].
  Eigen::MatrixXd A(F.rows() + 1, F.cols());
  A.row(0) = -c.transpose();
  A.bottomRows(F.rows()) = -F;
  Eigen::VectorXd b(F.rows() + 1);
  b(0) = d;
  b.tail(F.rows()) = g;
  return add_second_order_cone(SpMat(A.sparseView()), b, offset);
}

SpMat ConvexProblem::hessian_upper() const {
  SpMat P(n_, n_);
  P.setFromTriplets(p_.begin(), p_.end());
  P.makeCompressed();
  return P;
}

SpMat ConvexProblem::constraint_matrix() const {
  SpMat A(m_, n_);
  A.setFromTriplets(a_.begin(), a_.end());
  A.makeCompressed();
  return A;
}

Eigen::VectorXd ConvexProblem::rhs() const {
  return Eigen::Map<const Eigen::VectorXd>(b_.data(), static_cast<Eigen::Index>(b_.size()));
}

ConvexResult ConvexProblem::solve(const ConvexSettings& settings) const {
  return solve_conic(hessian_upper(), q_, constraint_matrix(), rhs(), cones_, settings);
}

ConvexResult solve_conic(const SpMat& P_upper, const Eigen::VectorXd& q, const SpMat& A, const Eigen::VectorXd& b,
                         const std::vector<Cone>& cones, const ConvexSettings& settings) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto n = static_cast<std::size_t>(q.size());
  const auto m = static_cast<std::size_t>(b.size());
  if (P_upper.rows() != q.size() || P_upper.cols() != q.size())
    throw InvalidInput("convex.P", "P must be n x n with n = q.size()");
  if (A.rows() != b.size() || A.cols() != q.size()) throw InvalidInput("convex.A", "A must be m x n");
  std::size_t total = 0;
  std::vector<std::uint32_t> types;
  std::vector<std::size_t> dims;
  for (const Cone& c : cones) {
    if (c.dim <= 0) throw InvalidInput("convex.cones", "cone dimension must be positive");
    total += static_cast<std::size_t>(c.dim);
    types.push_back(c.kind == ConeKind::Zero ? 0u : c.kind == ConeKind::Nonnegative ? 1u : 2u);
    dims.push_back(static_cast<std::size_t>(c.dim));
  }
  if (total != m) throw InvalidInput("convex.cones", fmt::format("cone dimensions sum to {}, A has {} rows", total, m));
  if (settings.max_iter <= 0) throw InvalidInput("convex.max_iter", "must be > 0");

  // Keep only the upper triangle (Clarabel's convention).
  SpMat Pu = SpMat(P_upper.triangularView<Eigen::Upper>());
  const Csc pc = to_csc(Pu);
  const Csc ac = to_csc(A);

  SlungClarabelSettings s{};
  s.max_iter = static_cast<std::uint32_t>(settings.max_iter);
  // The command's --time-limit bounds every solve (Clarabel's own limit: 0 = none).
  {
    const double left = command_time_left();
    double lim = settings.time_limit_s > 0.0 ? settings.time_limit_s : std::numeric_limits<double>::infinity();
    lim = std::min(lim, left);
    s.time_limit = std::isfinite(lim) ? std::max(lim, 1e-6) : 0.0;
  }
  s.tol_gap_abs = settings.tol_gap_abs;
  s.tol_gap_rel = settings.tol_gap_rel;
  s.tol_feas = settings.tol_feas;
  s.tol_infeas_abs = settings.tol_infeas_abs;
  s.tol_infeas_rel = settings.tol_infeas_rel;
  s.verbose = settings.verbose ? 1 : 0;
  s.equilibrate = settings.equilibrate ? 1 : 0;
  s.presolve = settings.presolve ? 1 : 0;
  s.refine_max_iter = static_cast<std::uint32_t>(std::max(0, settings.refine_max_iter));
  s.refine_reltol = settings.refine_reltol;
  s.cancel = settings.cancel;

  ConvexResult r;
  r.x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  r.z = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m));
  r.s = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m));
  SlungClarabelInfo info{};
  const int rc = slung_clarabel_solve(n, m, pc.colptr.data(), pc.rowval.data(), pc.nzval.data(), q.data(),
                                      ac.colptr.data(), ac.rowval.data(), ac.nzval.data(), b.data(), types.size(),
                                      types.data(), dims.data(), &s, r.x.data(), r.z.data(), r.s.data(), &info);
  r.solve_ms = ms_since(t0);
  if (rc != 0) {
    r.status = Status::NumericalError;
    r.solver_code = rc;
    r.message = fmt::format("Clarabel bridge rejected the problem (code {})", rc);
    return r;
  }
  r.solver_code = static_cast<int>(info.status);
  r.iterations = static_cast<int>(info.iterations);
  r.objective = info.obj_val;
  r.primal_residual = info.r_prim;
  r.dual_residual = info.r_dual;
  switch (info.status) {
    case 1: r.status = Status::Solved; r.message = "solved"; break;
    case 4:
      r.almost = true;
      r.status = settings.accept_almost_solved ? Status::Solved : Status::NumericalError;
      r.message = "almost solved (reduced accuracy)";
      break;
    case 2: r.status = Status::Infeasible; r.message = "primal infeasible"; break;
    case 3: r.status = Status::Infeasible; r.message = "dual infeasible (unbounded)"; break;
    case 5: r.status = Status::Infeasible; r.almost = true; r.message = "almost primal infeasible"; break;
    case 6: r.status = Status::Infeasible; r.almost = true; r.message = "almost dual infeasible"; break;
    case 7: r.status = Status::MaxIterations; r.message = "iteration limit"; break;
    case 8: r.status = Status::TimeLimit; r.message = "time limit"; break;
    case 10: r.status = Status::NumericalError; r.message = "insufficient progress"; break;
    case 11: r.status = Status::NumericalError; r.message = "cancelled (ConvexSettings::cancel)"; break;
    default: r.status = Status::NumericalError; r.message = fmt::format("numerical error (code {})", info.status); break;
  }
  if (r.status == Status::Solved && !r.x.allFinite()) {
    r.status = Status::NumericalError;
    r.message = "non-finite solution";
  }
  return r;
}

std::string clarabel_version() { return slung_clarabel_version(); }

}  // namespace slung::team
