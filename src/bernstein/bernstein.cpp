// Bernstein polynomials, seed Appendix B; see include/slung/bernstein/bernstein.hpp.
#include "slung/bernstein/bernstein.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::bernstein {
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Trip = Eigen::Triplet<double>;

constexpr int kMaxDegree = 40;  // <= kTable: the basis reads Pascal's triangle directly

void check_degree(int d, const char* field) {
  if (d < 0 || d > kMaxDegree)
    throw InvalidInput(field, fmt::format("degree must be in [0, {}], got {}", kMaxDegree, d));
}

void check_layout(const PiecewiseLayout& l) {
  if (l.segments < 1) throw InvalidInput("bernstein.segments", fmt::format("must be >= 1, got {}", l.segments));
  check_degree(l.degree, "bernstein.degree");
  if (!(l.segment_duration > 0.0) || !std::isfinite(l.segment_duration))
    throw InvalidInput("bernstein.segment_duration", fmt::format("must be > 0, got {}", l.segment_duration));
}

double ipow(double x, int n) {
  double r = 1.0;
  for (int i = 0; i < n; ++i) r *= x;
  return r;
}

/// d! / (d - r)!
double falling(int d, int r) {
  double f = 1.0;
  for (int i = 0; i < r; ++i) f *= d - i;
  return f;
}

// Pascal's triangle is exact in doubles up to here (< 2^53); built at compile time, so a lookup
// needs no initialization guard (binomial runs in evaluate3's inner loop).
constexpr int kTable = 56;
static_assert(kMaxDegree <= kTable, "the basis reads Pascal's triangle up to kMaxDegree");
constexpr auto kPascal = [] {
  std::array<std::array<double, kTable + 1>, kTable + 1> c{};
  for (int i = 0; i <= kTable; ++i) {
    c[static_cast<std::size_t>(i)][0] = c[static_cast<std::size_t>(i)][static_cast<std::size_t>(i)] = 1.0;
    for (int j = 1; j < i; ++j)
      c[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          c[static_cast<std::size_t>(i - 1)][static_cast<std::size_t>(j - 1)] + c[static_cast<std::size_t>(i - 1)][static_cast<std::size_t>(j)];
  }
  return c;
}();
}  // namespace

double binomial(int n, int k) {
  if (k < 0 || k > n || n < 0) return 0.0;
  if (n <= kTable) return kPascal[static_cast<std::size_t>(n)][static_cast<std::size_t>(k)];
  k = std::min(k, n - k);
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return std::round(r);
}

namespace {
/// The r-th derivative (per unit time, segment duration T) of the degree-d basis at tau into
/// out[0..d]; no allocation (evaluate3 runs in the samplers' inner loops). d, r checked by the caller.
void basis_derivative_into(int d, int r, double tau, double T, double* out) {
  for (int j = 0; j <= d; ++j) out[j] = 0.0;
  if (r > d) return;
  const int dl = d - r;
  // Powers as running products: the same products, in the same order, as ipow (bit-identical),
  // in O(d) instead of O(d^2) (evaluate3 is called ~1e5 times per team plan).
  std::array<double, kMaxDegree + 1> low, tp, sp;
  const double s = 1.0 - tau;
  tp[0] = sp[0] = 1.0;
  for (int j = 1; j <= dl; ++j) {
    tp[static_cast<std::size_t>(j)] = tp[static_cast<std::size_t>(j - 1)] * tau;
    sp[static_cast<std::size_t>(j)] = sp[static_cast<std::size_t>(j - 1)] * s;
  }
  for (int j = 0; j <= dl; ++j)
    low[static_cast<std::size_t>(j)] =
        kPascal[static_cast<std::size_t>(dl)][static_cast<std::size_t>(j)] * tp[static_cast<std::size_t>(j)] *
        sp[static_cast<std::size_t>(dl - j)];
  if (r == 0) {
    for (int j = 0; j <= d; ++j) out[j] = low[static_cast<std::size_t>(j)];
    return;
  }
  // d^r/dtau^r B_{d,j} = d!/(d-r)! sum_i (-1)^(r-i) C(r,i) B_{d-r, j-i}
  const double scale = falling(d, r) / ipow(T, r);
  std::array<double, kMaxDegree + 1> coef;  // (-1)^(r-i) C(r, i)
  for (int i = 0; i <= r; ++i)
    coef[static_cast<std::size_t>(i)] = (((r - i) % 2) ? -1.0 : 1.0) * kPascal[static_cast<std::size_t>(r)][static_cast<std::size_t>(i)];
  for (int j = 0; j <= d; ++j) {
    double acc = 0.0;
    for (int i = 0; i <= r; ++i) {
      const int m = j - i;
      if (m < 0 || m > dl) continue;
      acc += coef[static_cast<std::size_t>(i)] * low[static_cast<std::size_t>(m)];
    }
    out[j] = scale * acc;
  }
}
}  // namespace

Eigen::VectorXd basis(int d, double tau) {
  check_degree(d, "bernstein.degree");
  Eigen::VectorXd b(d + 1);
  basis_derivative_into(d, 0, tau, 1.0, b.data());
  return b;
}

Eigen::VectorXd basis_derivative(int d, int r, double tau, double T) {
  check_degree(d, "bernstein.degree");
  if (r < 0) throw InvalidInput("bernstein.order", "derivative order must be >= 0");
  Eigen::VectorXd out(d + 1);
  basis_derivative_into(d, r, tau, T, out.data());
  return out;
}

double evaluate(const Eigen::VectorXd& c, double tau) {
  if (c.size() == 0) return 0.0;
  Eigen::VectorXd w = c;
  for (Eigen::Index level = c.size() - 1; level > 0; --level)
    for (Eigen::Index i = 0; i < level; ++i) w(i) = (1.0 - tau) * w(i) + tau * w(i + 1);
  return w(0);
}

Eigen::MatrixXd monomial_matrix(int d) { return derivative_monomial_matrix(d, 0); }

Eigen::MatrixXd derivative_monomial_matrix(int d, int r) {
  check_degree(d, "bernstein.degree");
  if (r < 0 || r > d) throw InvalidInput("bernstein.order", fmt::format("order {} outside [0, {}]", r, d));
  // B_{d,j}(tau) = sum_{p >= j} C(d,j) C(d-j,p-j) (-1)^(p-j) tau^p; the r-th tau-derivative of
  // tau^p is p!/(p-r)! tau^(p-r). Row d - p holds the coefficient of tau^(p-r) (descending).
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(d + 1 - r, d + 1);
  for (int p = r; p <= d; ++p)
    for (int j = 0; j <= p; ++j)
      S(d - p, j) = binomial(d, j) * binomial(d - j, p - j) * (((p - j) % 2) ? -1.0 : 1.0) * falling(p, r);
  return S;
}

Eigen::MatrixXd derivative_matrix(int d, int r, double T) {
  check_degree(d, "bernstein.degree");
  if (r < 0 || r > d) throw InvalidInput("bernstein.order", fmt::format("order {} outside [0, {}]", r, d));
  if (!(T > 0.0)) throw InvalidInput("bernstein.segment_duration", "must be > 0");
  // hat c_m = d!/(d-r)! T^-r sum_i (-1)^(r-i) C(r,i) c_{m+i}   (r-th forward difference)
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(d + 1 - r, d + 1);
  const double scale = falling(d, r) / ipow(T, r);
  for (int m = 0; m <= d - r; ++m)
    for (int i = 0; i <= r; ++i) D(m, m + i) = scale * (((r - i) % 2) ? -1.0 : 1.0) * binomial(r, i);
  return D;
}

Eigen::MatrixXd elevation_matrix(int d, int e) {
  check_degree(d, "bernstein.degree");
  if (e < 0) throw InvalidInput("bernstein.elevation", "must be >= 0");
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(d + e + 1, d + 1);
  for (int i = 0; i <= d + e; ++i)
    for (int j = std::max(0, i - e); j <= std::min(d, i); ++j)
      E(i, j) = binomial(d, j) * binomial(e, i - j) / binomial(d + e, i);
  return E;
}

Eigen::MatrixXd subdivision_matrix(int d, double a, double b) {
  check_degree(d, "bernstein.degree");
  if (!(a >= 0.0 && b <= 1.0 && a < b)) throw InvalidInput("bernstein.subdivision", "need 0 <= a < b <= 1");
  Eigen::MatrixXd S(d + 1, d + 1);
  Eigen::VectorXd c(d + 1);
  for (int m = 0; m <= d; ++m)
    for (int j = 0; j <= d; ++j) {
      c.setZero();
      c(m) = 1.0;
      // blossom at (a x (d - j), b x j): one de Casteljau level per argument
      for (int r = 1; r <= d; ++r) {
        const double t = r <= d - j ? a : b;
        for (int i = 0; i <= d - r; ++i) c(i) = (1.0 - t) * c(i) + t * c(i + 1);
      }
      S(j, m) = c(0);
    }
  return S;
}

Eigen::MatrixXd segment_cost_hessian(int d, int r, double T) {
  check_degree(d, "bernstein.degree");
  if (r < 0) throw InvalidInput("bernstein.order", "must be >= 0");
  if (r > d) return Eigen::MatrixXd::Zero(d + 1, d + 1);
  const int n = d - r;
  // Gram matrix of the degree-n basis on [0,1]: C(n,i) C(n,j) / ((2n+1) C(2n, i+j)).
  Eigen::MatrixXd G(n + 1, n + 1);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) G(i, j) = binomial(n, i) * binomial(n, j) / ((2 * n + 1) * binomial(2 * n, i + j));
  const Eigen::MatrixXd D = derivative_matrix(d, r, T);
  Eigen::MatrixXd H = T * D.transpose() * G * D;  // dt = T dtau
  return 0.5 * (H + H.transpose());
}

int PiecewiseLayout::locate(double t, double* tau) const {
  int k = static_cast<int>(std::floor(t / segment_duration));
  k = std::clamp(k, 0, segments - 1);
  double s = (t - k * segment_duration) / segment_duration;
  if (tau) *tau = std::clamp(s, 0.0, 1.0);
  return k;
}

SpMat segment_block_diag(const Eigen::MatrixXd& M, int segments) {
  SpMat S(M.rows() * segments, M.cols() * segments);
  std::vector<Trip> t;
  t.reserve(static_cast<std::size_t>(M.size() * segments));
  for (int k = 0; k < segments; ++k)
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      for (Eigen::Index j = 0; j < M.cols(); ++j)
        if (M(i, j) != 0.0) t.emplace_back(k * M.rows() + i, k * M.cols() + j, M(i, j));
  S.setFromTriplets(t.begin(), t.end());
  return S;
}

SpMat axis_block_diag(const SpMat& M, int dim) {
  SpMat S(M.rows() * dim, M.cols() * dim);
  std::vector<Trip> t;
  for (int a = 0; a < dim; ++a)
    for (int k = 0; k < M.outerSize(); ++k)
      for (SpMat::InnerIterator it(M, k); it; ++it) t.emplace_back(a * M.rows() + it.row(), a * M.cols() + it.col(), it.value());
  S.setFromTriplets(t.begin(), t.end());
  return S;
}

SpMat cost_hessian(const PiecewiseLayout& layout, int r) {
  check_layout(layout);
  return segment_block_diag(segment_cost_hessian(layout.degree, r, layout.segment_duration), layout.segments);
}

SpMat evaluation_row(const PiecewiseLayout& layout, double t, int r) {
  check_layout(layout);
  double tau = 0.0;
  const int k = layout.locate(t, &tau);
  const Eigen::VectorXd b = basis_derivative(layout.degree, r, tau, layout.segment_duration);
  SpMat row(1, layout.coeffs_per_axis());
  std::vector<Trip> tr;
  for (int j = 0; j <= layout.degree; ++j)
    if (b(j) != 0.0) tr.emplace_back(0, layout.index(k, j), b(j));
  row.setFromTriplets(tr.begin(), tr.end());
  return row;
}

LinearConstraints boundary_constraints(const PiecewiseLayout& layout, const Eigen::VectorXd& start,
                                       const Eigen::VectorXd& end) {
  check_layout(layout);
  const int d = layout.degree;
  const double T = layout.segment_duration;
  const int rows = static_cast<int>(start.size() + end.size());
  LinearConstraints c;
  c.A.resize(rows, layout.coeffs_per_axis());
  c.b.resize(rows);
  std::vector<Trip> t;
  int row = 0;
  for (int eta = 0; eta < start.size(); ++eta, ++row) {
    const Eigen::VectorXd b = basis_derivative(d, eta, 0.0, T);
    for (int j = 0; j <= d; ++j)
      if (b(j) != 0.0) t.emplace_back(row, layout.index(0, j), b(j));
    c.b(row) = start(eta);
  }
  for (int eta = 0; eta < end.size(); ++eta, ++row) {
    const Eigen::VectorXd b = basis_derivative(d, eta, 1.0, T);
    for (int j = 0; j <= d; ++j)
      if (b(j) != 0.0) t.emplace_back(row, layout.index(layout.segments - 1, j), b(j));
    c.b(row) = end(eta);
  }
  c.A.setFromTriplets(t.begin(), t.end());
  return c;
}

LinearConstraints continuity_constraints(const PiecewiseLayout& layout, int max_order) {
  check_layout(layout);
  if (max_order < 0 || max_order > layout.degree)
    throw InvalidInput("bernstein.continuity_order", fmt::format("must be in [0, {}], got {}", layout.degree, max_order));
  const int d = layout.degree;
  const double T = layout.segment_duration;
  const int rows = (layout.segments - 1) * (max_order + 1);
  LinearConstraints c;
  c.A.resize(rows, layout.coeffs_per_axis());
  c.b = Eigen::VectorXd::Zero(rows);
  std::vector<Trip> t;
  std::vector<Eigen::VectorXd> end(max_order + 1), begin(max_order + 1);
  for (int eta = 0; eta <= max_order; ++eta) {
    end[eta] = basis_derivative(d, eta, 1.0, T);
    begin[eta] = basis_derivative(d, eta, 0.0, T);
  }
  int row = 0;
  for (int k = 0; k + 1 < layout.segments; ++k)
    for (int eta = 0; eta <= max_order; ++eta, ++row)
      for (int j = 0; j <= d; ++j) {
        if (end[eta](j) != 0.0) t.emplace_back(row, layout.index(k, j), end[eta](j));
        if (begin[eta](j) != 0.0) t.emplace_back(row, layout.index(k + 1, j), -begin[eta](j));
      }
  c.A.setFromTriplets(t.begin(), t.end());
  return c;
}

LinearConstraints stack(const LinearConstraints& a, const LinearConstraints& b) {
  if (a.A.rows() == 0) return b;
  if (b.A.rows() == 0) return a;
  if (a.A.cols() != b.A.cols()) throw InvalidInput("bernstein.constraints", "column counts differ");
  LinearConstraints c;
  c.A.resize(a.A.rows() + b.A.rows(), a.A.cols());
  std::vector<Trip> t;
  for (int k = 0; k < a.A.outerSize(); ++k)
    for (SpMat::InnerIterator it(a.A, k); it; ++it) t.emplace_back(it.row(), it.col(), it.value());
  for (int k = 0; k < b.A.outerSize(); ++k)
    for (SpMat::InnerIterator it(b.A, k); it; ++it) t.emplace_back(a.A.rows() + it.row(), it.col(), it.value());
  c.A.setFromTriplets(t.begin(), t.end());
  c.b.resize(a.b.size() + b.b.size());
  c.b << a.b, b.b;
  return c;
}

PiecewiseBernstein::PiecewiseBernstein(const PiecewiseLayout& layout, Eigen::MatrixXd control_points)
    : layout_(layout), cp_(std::move(control_points)) {
  check_layout(layout_);
  if (cp_.rows() != layout_.coeffs_per_axis())
    throw InvalidInput("bernstein.control_points",
                       fmt::format("expected {} rows (segments x (degree+1)), got {}", layout_.coeffs_per_axis(), cp_.rows()));
}

PiecewiseBernstein PiecewiseBernstein::from_stacked(const PiecewiseLayout& layout, const Eigen::VectorXd& c, int dim) {
  check_layout(layout);
  if (dim < 1 || c.size() != static_cast<Eigen::Index>(layout.coeffs_per_axis()) * dim)
    throw InvalidInput("bernstein.control_points", "stacked vector size does not match layout x dim");
  return PiecewiseBernstein(layout, Eigen::Map<const Eigen::MatrixXd>(c.data(), layout.coeffs_per_axis(), dim));
}

Eigen::MatrixXd PiecewiseBernstein::segment_control_points(int k) const {
  SLUNG_ASSERT(k >= 0 && k < layout_.segments);
  return cp_.middleRows(layout_.index(k, 0), layout_.degree + 1);
}

Eigen::VectorXd PiecewiseBernstein::stacked() const {
  return Eigen::Map<const Eigen::VectorXd>(cp_.data(), cp_.size());
}

Eigen::VectorXd PiecewiseBernstein::evaluate(double t, int r) const {
  double tau = 0.0;
  const int k = layout_.locate(std::clamp(t, 0.0, duration()), &tau);
  const Eigen::VectorXd b = basis_derivative(layout_.degree, r, tau, layout_.segment_duration);
  return cp_.middleRows(layout_.index(k, 0), layout_.degree + 1).transpose() * b;
}

Vec3 PiecewiseBernstein::evaluate3(double t, int r) const {
  SLUNG_ASSERT(dim() == 3);
  if (r < 0) throw InvalidInput("bernstein.order", "derivative order must be >= 0");
  double tau = 0.0;
  const int k = layout_.locate(std::clamp(t, 0.0, duration()), &tau);
  const int d = layout_.degree;
  std::array<double, kMaxDegree + 1> b;
  basis_derivative_into(d, r, tau, layout_.segment_duration, b.data());
  const Eigen::Index row0 = layout_.index(k, 0);
  Vec3 v = Vec3::Zero();
  for (int j = 0; j <= d; ++j) v += b[static_cast<std::size_t>(j)] * cp_.row(row0 + j).transpose();
  return v;
}

PiecewiseBernstein PiecewiseBernstein::derivative(int r) const {
  if (r < 0 || r > layout_.degree) throw InvalidInput("bernstein.order", "derivative order outside [0, degree]");
  PiecewiseLayout l = layout_;
  l.degree = layout_.degree - r;
  const Eigen::MatrixXd D = derivative_matrix(layout_.degree, r, layout_.segment_duration);
  Eigen::MatrixXd out(l.coeffs_per_axis(), dim());
  for (int k = 0; k < layout_.segments; ++k) out.middleRows(l.index(k, 0), l.degree + 1) = D * segment_control_points(k);
  return PiecewiseBernstein(l, std::move(out));
}

PiecewiseBernstein PiecewiseBernstein::elevate(int e) const {
  PiecewiseLayout l = layout_;
  l.degree = layout_.degree + e;
  const Eigen::MatrixXd E = elevation_matrix(layout_.degree, e);
  Eigen::MatrixXd out(l.coeffs_per_axis(), dim());
  for (int k = 0; k < layout_.segments; ++k) out.middleRows(l.index(k, 0), l.degree + 1) = E * segment_control_points(k);
  return PiecewiseBernstein(l, std::move(out));
}

std::vector<double> PiecewiseBernstein::sample_times(double dt) const {
  if (!(dt > 0.0)) throw InvalidInput("bernstein.dt", "must be > 0");
  std::vector<double> ts;
  const double tf = duration();
  const auto n = static_cast<long>(std::ceil(tf / dt - 1e-9));
  for (long i = 0; i < n; ++i) ts.push_back(std::min(i * dt, tf));
  ts.push_back(tf);
  return ts;
}

}  // namespace slung::bernstein
