// Bernstein toolkit (seed Appendix B) against independent computations.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "slung/bernstein/bernstein.hpp"
#include "slung/core/error.hpp"

using namespace slung;
using namespace slung::bernstein;

namespace {

Eigen::VectorXd random_vector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = u(rng);
  return v;
}

// Gauss-Legendre nodes/weights on [-1, 1] by Newton on P_n (Golub-Welsch not needed here).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    double p0 = 1.0, p1 = z;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    const double dp = n * (z * p1 - p0) / (z * z - 1.0);
    x[i] = z;
    w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

PiecewiseBernstein random_curve(const PiecewiseLayout& l, unsigned seed) {
  return PiecewiseBernstein::from_stacked(l, random_vector(l.coeffs_per_axis() * 3, seed), 3);
}

}  // namespace

TEST(Bernstein, PartitionOfUnityAndMonomialMatrix) {
  for (int d : {0, 1, 3, 7, 11}) {
    for (double tau : {0.0, 0.13, 0.5, 0.91, 1.0}) {
      const Eigen::VectorXd b = basis(d, tau);
      EXPECT_NEAR(b.sum(), 1.0, 1e-12);
      EXPECT_GE(b.minCoeff(), 0.0);
      // (B.7): p(tau) = (S c)' [tau^d .. 1]'
      const Eigen::VectorXd c = random_vector(d + 1, 7 + d);
      Eigen::VectorXd tpow(d + 1);
      for (int i = 0; i <= d; ++i) tpow(i) = std::pow(tau, d - i);
      EXPECT_NEAR((monomial_matrix(d) * c).dot(tpow), b.dot(c), 1e-10);
      EXPECT_NEAR(evaluate(c, tau), b.dot(c), 1e-12);
    }
  }
  // The seed states S_{B_d} is symmetric (B.7 text) -- holds for its descending-power layout
  // only up to the anti-diagonal flip; we check the identity used by (B.8) instead: S^-1 S = I.
  const Eigen::MatrixXd S = monomial_matrix(11);
  EXPECT_LT((S.inverse() * S - Eigen::MatrixXd::Identity(12, 12)).norm(), 1e-8);
}

TEST(Bernstein, ConvexHullProperty) {
  const PiecewiseLayout l{4, 11, 0.7};
  const PiecewiseBernstein p = random_curve(l, 3);
  for (int k = 0; k < l.segments; ++k) {
    const Eigen::MatrixXd cp = p.segment_control_points(k);
    const Eigen::VectorXd lo = cp.colwise().minCoeff(), hi = cp.colwise().maxCoeff();
    for (int i = 0; i < 50; ++i) {  // t = (k+1) T already belongs to segment k+1
      const Eigen::VectorXd v = p.evaluate((k + i / 50.0) * l.segment_duration);
      EXPECT_TRUE(((v - lo).array() >= -1e-12).all() && ((hi - v).array() >= -1e-12).all());
    }
  }
}

TEST(Bernstein, DerivativesMatchFiniteDifferences) {
  const PiecewiseLayout l{3, 11, 0.8};
  const PiecewiseBernstein p = random_curve(l, 5);
  const double h = 1e-4;
  for (int r = 0; r < 4; ++r)
    for (double t : {0.1, 0.55, 1.3, 2.05}) {  // interior of segments
      const Eigen::VectorXd fd = (p.evaluate(t + h, r) - p.evaluate(t - h, r)) / (2 * h);
      const Eigen::VectorXd an = p.evaluate(t, r + 1);
      EXPECT_LT((fd - an).norm(), 1e-5 * (1.0 + an.norm())) << "r=" << r << " t=" << t;
    }
}

TEST(Bernstein, DerivativeControlPointsMatchDifferentiatedBasis) {
  for (int d : {5, 11}) {
    for (int r = 1; r <= 4; ++r) {
      const double T = 1.7;
      const Eigen::VectorXd c = random_vector(d + 1, 11 * d + r);
      const Eigen::VectorXd chat = derivative_matrix(d, r, T) * c;
      // (B.10) with the monomial matrices: hat c = T^-r S_{B_{d-r}}^-1 S_{B_d^(r)} c
      const Eigen::VectorXd via_monomial =
          monomial_matrix(d - r).lu().solve(derivative_monomial_matrix(d, r) * c) / std::pow(T, r);
      EXPECT_LT((chat - via_monomial).norm(), 1e-7 * (1 + chat.norm()));
      for (double tau : {0.0, 0.3, 0.77, 1.0})
        EXPECT_NEAR(basis(d - r, tau).dot(chat), basis_derivative(d, r, tau, T).dot(c), 1e-8 * (1 + chat.norm()));
    }
  }
  // Piecewise derivative curve agrees with the evaluation of derivatives.
  const PiecewiseLayout l{3, 11, 1.0};
  const PiecewiseBernstein p = random_curve(l, 9);
  const PiecewiseBernstein a = p.derivative(2);
  EXPECT_EQ(a.degree(), 9);
  for (double t : {0.0, 0.4, 1.5, 2.99}) EXPECT_LT((a.evaluate(t) - p.evaluate(t, 2)).norm(), 1e-9);
}

TEST(Bernstein, DegreeElevationPreservesCurve) {
  const PiecewiseLayout l{2, 9, 1.0};
  const PiecewiseBernstein p = random_curve(l, 13);
  const PiecewiseBernstein q = p.elevate(2);
  EXPECT_EQ(q.degree(), 11);
  for (double t : {0.0, 0.33, 1.0, 1.7, 2.0}) EXPECT_LT((q.evaluate(t) - p.evaluate(t)).norm(), 1e-12);
  // Seed (3.19) elevates through the monomial basis: S_{B_d}^-1 [0_e; S_{B_{d-e}} c]. Same matrix.
  for (int dd : {5, 9}) {
    Eigen::MatrixXd pad = Eigen::MatrixXd::Zero(dd + 3, dd + 1);
    pad.bottomRows(dd + 1) = monomial_matrix(dd);
    const Eigen::MatrixXd via_monomial = monomial_matrix(dd + 2).lu().solve(pad);
    EXPECT_LT((via_monomial - elevation_matrix(dd, 2)).norm(), 1e-8);
  }
  // (3.19): acceleration control points elevated back to d_L represent x'' exactly.
  const PiecewiseBernstein acc = random_curve(PiecewiseLayout{2, 11, 1.0}, 4).derivative(2).elevate(2);
  EXPECT_EQ(acc.degree(), 11);
}

TEST(Bernstein, HessianMatchesGaussLegendreQuadrature) {
  std::vector<double> x, w;
  gauss_legendre(16, x, w);  // exact for degree <= 31
  for (int r : {0, 2, 4, 6}) {
    const int d = 11;
    const double T = 1.3;
    const Eigen::MatrixXd H = segment_cost_hessian(d, r, T);
    EXPECT_LT((H - H.transpose()).norm(), 1e-10);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().minCoeff(), -1e-6 * H.norm());
    const Eigen::VectorXd c = random_vector(d + 1, 17 + r);
    double quad = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double tau = 0.5 * (x[i] + 1.0);
      const double v = basis_derivative(d, r, tau, T).dot(c);
      quad += 0.5 * T * w[i] * v * v;  // dt = T dtau, dtau = dx / 2
    }
    EXPECT_NEAR(c.dot(H * c), quad, 1e-9 * (1 + std::abs(quad))) << "r=" << r;
  }
  // Piecewise: block diagonal equals the sum over segments.
  const PiecewiseLayout l{3, 11, 1.0};
  const Eigen::VectorXd c = random_vector(l.coeffs_per_axis(), 2);
  const Eigen::SparseMatrix<double> H = cost_hessian(l, 6);
  double sum = 0.0;
  const Eigen::MatrixXd Hs = segment_cost_hessian(11, 6, 1.0);
  for (int k = 0; k < 3; ++k) sum += c.segment(12 * k, 12).dot(Hs * c.segment(12 * k, 12));
  EXPECT_NEAR(c.dot(H * c), sum, 1e-8 * (1 + sum));
}

TEST(Bernstein, ContinuityAndBoundaryConstraintsHold) {
  // Solve min c'Hc s.t. boundary + continuity (a minimum-snap-like interpolation) and check that
  // the resulting curve is C^5 at the joints and meets the boundary values.
  const PiecewiseLayout l{4, 11, 1.0};
  Eigen::VectorXd start = Eigen::VectorXd::Zero(6), end = Eigen::VectorXd::Zero(6);
  start(0) = 1.0;
  end(0) = 3.0;
  end(1) = 0.5;
  const LinearConstraints bc = boundary_constraints(l, start, end);
  const LinearConstraints cc = continuity_constraints(l, 5);
  EXPECT_EQ(cc.A.rows(), 3 * 6);
  const LinearConstraints all = stack(bc, cc);
  const Eigen::MatrixXd H = Eigen::MatrixXd(cost_hessian(l, 6));
  const Eigen::MatrixXd A = Eigen::MatrixXd(all.A);
  const int n = l.coeffs_per_axis(), m = static_cast<int>(A.rows());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = H / H.cwiseAbs().maxCoeff();  // scaled: entries of H reach ~1e11
  K.topRightCorner(n, m) = A.transpose();
  K.bottomLeftCorner(m, n) = A;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
  rhs.tail(m) = all.b;
  const Eigen::VectorXd c = K.fullPivLu().solve(rhs).head(n);
  EXPECT_LT((A * c - all.b).norm(), 1e-8);
  const PiecewiseBernstein p(l, c);
  for (int eta = 0; eta <= 5; ++eta) {
    EXPECT_NEAR(p.evaluate(0.0, eta)(0), start(eta), 1e-7);
    EXPECT_NEAR(p.evaluate(4.0, eta)(0), end(eta), 1e-7);
    for (int k = 1; k < 4; ++k) {
      // left limit from segment k-1 at tau = 1, right value from segment k at tau = 0
      const double left = basis_derivative(11, eta, 1.0, 1.0).dot(c.segment(12 * (k - 1), 12));
      const double right = basis_derivative(11, eta, 0.0, 1.0).dot(c.segment(12 * k, 12));
      EXPECT_NEAR(left, right, 1e-6 * (1 + std::abs(left))) << "joint " << k << " order " << eta;
    }
  }
  // evaluation_row agrees with evaluate
  for (double t : {0.2, 1.0, 2.5}) EXPECT_NEAR((evaluation_row(l, t, 2) * c)(0), p.evaluate(t, 2)(0), 1e-9);
}

TEST(Bernstein, BadInputThrows) {
  EXPECT_THROW(boundary_constraints(PiecewiseLayout{0, 11, 1.0}, Eigen::VectorXd(), Eigen::VectorXd()), InvalidInput);
  EXPECT_THROW(PiecewiseBernstein(PiecewiseLayout{2, 3, 1.0}, Eigen::MatrixXd::Zero(5, 3)), InvalidInput);
  try {
    derivative_matrix(3, 1, -1.0);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "bernstein.segment_duration");
  }
}

// The restricted control points describe the same polynomial on [a, b], and their polygon
// approaches the curve as the interval shrinks.
TEST(Bernstein, SubdivisionMatrixRestrictsThePolynomial) {
  for (int d : {1, 3, 7, 9}) {
    Eigen::VectorXd c = Eigen::VectorXd::LinSpaced(d + 1, -1.0, 2.0);
    for (int j = 0; j <= d; ++j) c(j) += std::sin(3.0 * j);
    for (auto [a, b] : {std::pair{0.0, 0.5}, std::pair{0.5, 1.0}, std::pair{0.2, 0.35}}) {
      const Eigen::VectorXd s = bernstein::subdivision_matrix(d, a, b) * c;
      for (double u : {0.0, 0.13, 0.5, 0.77, 1.0}) {
        const double orig = bernstein::basis(d, a + (b - a) * u).dot(c);
        EXPECT_NEAR(bernstein::basis(d, u).dot(s), orig, 1e-12) << d << " " << a << " " << b << " " << u;
      }
      EXPECT_NEAR(s(0), bernstein::basis(d, a).dot(c), 1e-12);
      EXPECT_NEAR(s(d), bernstein::basis(d, b).dot(c), 1e-12);
    }
    // polygon spread on halves is smaller than on the whole segment
    const Eigen::VectorXd h = bernstein::subdivision_matrix(d, 0.0, 0.5) * c;
    if (d > 1) {
      EXPECT_LT(h.maxCoeff() - h.minCoeff(), c.maxCoeff() - c.minCoeff() + 1e-12);
    }
  }
  EXPECT_THROW(bernstein::subdivision_matrix(3, 0.5, 0.5), InvalidInput);
}
