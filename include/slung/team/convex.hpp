#pragma once
// A small C++ front end to the Clarabel interior-point solver (rust/slung_clarabel, C ABI).
//
//   minimize    1/2 x' P x + q' x
//   subject to  A x + s = b,   s in K = K_1 x K_2 x ... (in the order the rows were added)
//
// with cones K_i: zero cone (equalities), nonnegative orthant (inequalities A x <= b) and
// second-order cones { (t, u) : |u| <= t } of a given dimension (t first).
// Rows are added block by block; consecutive blocks of the same zero/nonnegative kind are merged.
// P is symmetric; only its upper triangle is sent to the solver (duplicate entries are summed).
//
// Failure tiers (STYLE.md): wrong sizes / out-of-range indices / NaN -> InvalidInput;
// solver outcomes -> ConvexResult::status (never an exception).
#include <atomic>
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

#include "slung/core/status.hpp"

namespace slung::team {

enum class ConeKind { Zero, Nonnegative, SecondOrder };

struct Cone {
  ConeKind kind = ConeKind::Zero;
  int dim = 0;
};

struct ConvexSettings {
  int max_iter = 200;
  double time_limit_s = 0.0;        // [s] 0 = unlimited
  double tol_gap_abs = 1e-8;
  double tol_gap_rel = 1e-8;
  double tol_feas = 1e-8;
  double tol_infeas_abs = 1e-8;
  double tol_infeas_rel = 1e-8;
  bool accept_almost_solved = true; // Clarabel "AlmostSolved" (reduced accuracy) -> Status::Solved
  bool equilibrate = true;
  bool presolve = true;
  int refine_max_iter = 10;         // Clarabel's iterative refinement per KKT solve (its defaults)
  double refine_reltol = 1e-13;
  bool verbose = false;
  // Null, or a flag another thread sets (non-zero) to stop the solve at its next iteration
  // (status NumericalError, message "cancelled"): a speculative solve whose answer is no longer
  // needed. Not owned; must outlive the solve.
  const std::atomic<int>* cancel = nullptr;
};

/// Solver outcome. status: Solved | Infeasible (primal or dual infeasible, also "almost") |
/// MaxIterations | TimeLimit | NumericalError (also insufficient progress, rejected data).
struct ConvexResult {
  Status status = Status::NumericalError;
  Eigen::VectorXd x;                // primal solution (n)
  Eigen::VectorXd z;                // dual variables of the constraints (m), in the dual cone
  Eigen::VectorXd s;                // slacks b - A x (m), in the cone
  double objective = 0.0;           // 1/2 x'Px + q'x
  int iterations = 0;
  double solve_ms = 0.0;            // [ms] wall time of the bridge call (setup + solve)
  double primal_residual = 0.0;
  double dual_residual = 0.0;
  int solver_code = 0;              // raw Clarabel status (rust/slung_clarabel/src/lib.rs), or
                                    // a negative bridge error code
  bool almost = false;              // Clarabel reported a reduced-accuracy outcome
  std::string message;              // human-readable outcome, e.g. "primal infeasible"
  bool ok() const { return status == Status::Solved; }
};

/// Problem builder. Variables are indexed 0..n-1; constraint rows in order of addition.
class ConvexProblem {
 public:
  explicit ConvexProblem(int num_variables);

  int num_variables() const { return n_; }
  int num_constraints() const { return m_; }
  const std::vector<Cone>& cones() const { return cones_; }

  // ---- objective -------------------------------------------------------------------------
  /// P(i,j) += v, and P(j,i) += v when i != j (keeps P symmetric).
  void add_hessian_entry(int i, int j, double v);
  /// P[offset.., offset..] += scale * H for a symmetric H (dense or sparse).
  void add_hessian(const Eigen::SparseMatrix<double>& H, int offset = 0, double scale = 1.0);
  void add_hessian(const Eigen::MatrixXd& H, int offset = 0, double scale = 1.0);
  /// q(i) += v
  void add_linear(int i, double v);
  /// q[offset .. offset + g.size()) += g
  void add_linear(const Eigen::VectorXd& g, int offset = 0);

  // ---- constraints (each returns the index of its first row) -------------------------------
  /// A x = b. Columns of A map to variables offset.. offset + A.cols().
  int add_equalities(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, int offset = 0);
  int add_equalities(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset = 0);
  /// A x <= b (nonnegative cone on s = b - A x).
  int add_inequalities(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, int offset = 0);
  int add_inequalities(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset = 0);
  /// lo <= x_i <= hi (either side may be +-infinity and is then skipped).
  int add_bounds(int i, double lo, double hi);
  /// lo <= a' x <= hi for a sparse row a given as (index, value) pairs.
  int add_range(const std::vector<std::pair<int, double>>& row, double lo, double hi);
  /// b - A x in the second-order cone of dimension A.rows(): |(b - A x)_{1:}| <= (b - A x)_0.
  int add_second_order_cone(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, int offset = 0);
  int add_second_order_cone(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int offset = 0);
  /// | F x + g | <= c' x + d   (the usual SOC form; F: k x n, c: n).
  int add_norm_constraint(const Eigen::MatrixXd& F, const Eigen::VectorXd& g, const Eigen::VectorXd& c,
                          double d, int offset = 0);

  // ---- solve ------------------------------------------------------------------------------
  ConvexResult solve(const ConvexSettings& settings = {}) const;

  /// Assembled data (P upper triangle, A, q, b), e.g. for tests and debugging.
  Eigen::SparseMatrix<double> hessian_upper() const;
  Eigen::SparseMatrix<double> constraint_matrix() const;
  const Eigen::VectorXd& linear() const { return q_; }
  Eigen::VectorXd rhs() const;

 private:
  int push_rows(ConeKind kind, const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b, int offset);
  int n_ = 0;
  int m_ = 0;
  std::vector<Eigen::Triplet<double>> p_;   // upper-triangle entries
  std::vector<Eigen::Triplet<double>> a_;
  Eigen::VectorXd q_;
  std::vector<double> b_;
  std::vector<Cone> cones_;
};

/// Raw entry point: P (upper triangle, CSC, compressed), A (CSC, compressed), cones in row order.
ConvexResult solve_conic(const Eigen::SparseMatrix<double>& P_upper, const Eigen::VectorXd& q,
                         const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& b,
                         const std::vector<Cone>& cones, const ConvexSettings& settings = {});

/// Version string of the Rust bridge and Clarabel.
std::string clarabel_version();

}  // namespace slung::team
