#pragma once
// Bernstein polynomials and piecewise Bernstein trajectories, seed Appendix B and (3.8)-(3.14).
//
// Conventions (docs/team_load.md):
//  * Control points are 0-based: j = 0..d (the seed's j = 1..d+1). On a segment of duration T
//    starting at t_k, p(t) = sum_j c_j B_{d,j}(tau), tau = (t - t_k) / T in [0, 1], and
//    B_{d,j}(tau) = C(d, j) tau^j (1 - tau)^(d - j)                                   seed (B.1)
//  * Derivatives are with respect to time t (a factor T^-r relative to d/dtau).
//  * Piecewise layout, seed (3.10): one axis is a vector of n_B (d + 1) coefficients,
//    segment-major: index k (d + 1) + j. A multi-axis curve stores one column per axis
//    (control_points(): (n_B (d+1)) x dim), so the stacked vector [c_x; c_y; c_z] of (3.10) is
//    the column-major flattening of that matrix.
//  * Matrices acting on one axis are returned per axis; use axis_block_diag() to repeat them.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "slung/core/types.hpp"

namespace slung::bernstein {

/// Binomial coefficient C(n, k) as double (0 outside 0 <= k <= n).
double binomial(int n, int k);

// ---- single segment (tau in [0, 1], duration T) ------------------------------------------

/// Basis values B_{d,j}(tau), j = 0..d.
Eigen::VectorXd basis(int d, double tau);
/// r-th time derivative of the basis on a segment of duration T: d^r/dt^r B_{d,j}((t-t_k)/T).
Eigen::VectorXd basis_derivative(int d, int r, double tau, double T = 1.0);
/// p(tau) for control points c (size d+1), de Casteljau (numerically stable).
double evaluate(const Eigen::VectorXd& c, double tau);

/// S_{B_d} of seed (B.7): p(tau) = (S c)' [tau^d ... tau 1]' (rows: descending powers).
Eigen::MatrixXd monomial_matrix(int d);
/// S_{B_d^(r)} of seed (B.9): ((d+1-r) x (d+1)), p^(r)(tau) = (S c)' [tau^(d-r) ... 1]',
/// derivative with respect to tau (not t).
Eigen::MatrixXd derivative_monomial_matrix(int d, int r);
/// Derivative control points, seed (B.10): hat c = D c with D ((d+1-r) x (d+1)) such that
/// d^r p / dt^r = sum_j hat c_j B_{d-r,j}(tau) on a segment of duration T.
/// Computed by the difference formula (equal to T^-r S_{B_{d-r}}^-1 S_{B_d^(r)}).
Eigen::MatrixXd derivative_matrix(int d, int r, double T = 1.0);
/// Degree elevation d -> d + e: E ((d+e+1) x (d+1)) with the same polynomial for E c.
Eigen::MatrixXd elevation_matrix(int d, int e);
/// Subdivision (de Casteljau / blossoming): S ((d+1) x (d+1)) with S c the control points of
/// the same polynomial restricted to [a, b] (0 <= a < b <= 1), reparametrized to [0, 1].
/// (S c)_j is the blossom at (a x (d - j), b x j). The restricted control polygons converge to
/// the curve as b - a shrinks, which makes control-point constraints less conservative.
Eigen::MatrixXd subdivision_matrix(int d, double a, double b);
/// Exact H ((d+1) x (d+1), symmetric PSD) with  int_0^T (d^r p/dt^r)^2 dt = c' H c.
/// (No factor 1/2: the seed's (3.5) J_L = 1/2 int |.|^2 corresponds to 1/2 c' H c.)
/// segment_cost_hessian(n, 0, 1.0) is the Gram matrix of the degree-n basis on [0, 1].
/// Numerics: for r = 6, d = 11 the entries reach ~1e11 with a 6-dim null space per segment; in an
/// interior-point QP prefer variables y = derivative_matrix(d, r, T) c / s with objective
/// T s^2 y' Gram(d - r) y (docs/team_load.md, section 7) -- the direct c'Hc form stalls far from
/// the optimum.
Eigen::MatrixXd segment_cost_hessian(int d, int r, double T = 1.0);

// ---- piecewise, uniform segment duration --------------------------------------------------

struct PiecewiseLayout {
  int segments = 15;                // n_B
  int degree = 11;                  // d
  double segment_duration = 1.0;    // [s] T, uniform (seed: t_{k+1} - t_k = 1)
  int coeffs_per_segment() const { return degree + 1; }
  int coeffs_per_axis() const { return segments * (degree + 1); }
  double duration() const { return segments * segment_duration; }
  /// Index of control point j of segment k in an axis vector.
  int index(int k, int j) const { return k * (degree + 1) + j; }
  /// Segment containing t (clamped to [0, segments-1]) and the local tau in [0, 1].
  int locate(double t, double* tau) const;
};

/// Linear equality constraints A c = b on one axis vector.
struct LinearConstraints {
  Eigen::SparseMatrix<double> A;
  Eigen::VectorXd b;
};

/// Block-diagonal H_L of seed (3.12) for one axis: int_0^{n_B T} (p^(r))^2 dt = c' H c.
Eigen::SparseMatrix<double> cost_hessian(const PiecewiseLayout& layout, int r);
/// Sparse row (1 x coeffs_per_axis) with row * c = p^(r)(t).
Eigen::SparseMatrix<double> evaluation_row(const PiecewiseLayout& layout, double t, int r = 0);
/// Boundary conditions, seed (3.13): p^(eta)(0) = start(eta), p^(eta)(t_f) = end(eta) for
/// eta = 0 .. start.size()-1 (start/end may differ in size; an empty vector imposes nothing).
LinearConstraints boundary_constraints(const PiecewiseLayout& layout, const Eigen::VectorXd& start,
                                       const Eigen::VectorXd& end);
/// Continuity, seed (3.14): p_k^(eta)(t_k) = p_{k+1}^(eta)(t_k) at every interior joint for
/// eta = 0 .. max_order (seed: max_order = 5 for the load, 3 for the tensions). b = 0.
LinearConstraints continuity_constraints(const PiecewiseLayout& layout, int max_order);
/// Sparse block-diagonal repetition of a per-segment matrix M over all segments: maps an axis
/// vector of layout `from` to per-segment blocks M c^k (e.g. derivative_matrix, elevation_matrix).
Eigen::SparseMatrix<double> segment_block_diag(const Eigen::MatrixXd& M, int segments);
/// diag(M, M, ..., M) with `dim` copies (for [c_x; c_y; c_z]).
Eigen::SparseMatrix<double> axis_block_diag(const Eigen::SparseMatrix<double>& M, int dim);
/// Stack two constraint sets.
LinearConstraints stack(const LinearConstraints& a, const LinearConstraints& b);

/// Piecewise Bernstein curve in R^dim (dim = 3 for positions / tension vectors).
class PiecewiseBernstein {
 public:
  PiecewiseBernstein() = default;
  /// control_points: (layout.coeffs_per_axis()) x dim, column = axis (see file comment).
  PiecewiseBernstein(const PiecewiseLayout& layout, Eigen::MatrixXd control_points);
  /// From the stacked vector [c_x; c_y; ...] of (3.10).
  static PiecewiseBernstein from_stacked(const PiecewiseLayout& layout, const Eigen::VectorXd& c, int dim);

  const PiecewiseLayout& layout() const { return layout_; }
  int dim() const { return static_cast<int>(cp_.cols()); }
  int degree() const { return layout_.degree; }
  int segments() const { return layout_.segments; }
  double duration() const { return layout_.duration(); }
  const Eigen::MatrixXd& control_points() const { return cp_; }
  /// Control points of segment k: (d+1) x dim.
  Eigen::MatrixXd segment_control_points(int k) const;
  Eigen::VectorXd stacked() const;

  /// r-th time derivative at t (t clamped to [0, duration]).
  Eigen::VectorXd evaluate(double t, int r = 0) const;
  /// Same for dim == 3.
  Vec3 evaluate3(double t, int r = 0) const;
  /// r-th derivative as a piecewise Bernstein curve of degree d - r, seed (B.10).
  PiecewiseBernstein derivative(int r = 1) const;
  /// Same curve with degree d + e.
  PiecewiseBernstein elevate(int e) const;
  /// Uniform samples t = 0, dt, ..., duration (last sample exactly at duration).
  std::vector<double> sample_times(double dt) const;

 private:
  PiecewiseLayout layout_;
  Eigen::MatrixXd cp_;
};

}  // namespace slung::bernstein
