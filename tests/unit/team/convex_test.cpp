// Clarabel front end against closed-form / KKT solutions.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "slung/core/error.hpp"
#include "slung/team/convex.hpp"

using namespace slung;
using namespace slung::team;

TEST(Convex, EqualityQpMatchesKkt) {
  // min 1/2 x'Px + q'x  s.t. A x = b: solve [P A'; A 0][x; y] = [-q; b] directly.
  Eigen::MatrixXd M(4, 4);
  M << 4, 1, 0, 0.5, 1, 3, 0.2, 0, 0, 0.2, 2, 0.1, 0.5, 0, 0.1, 5;
  const Eigen::MatrixXd P = M.transpose() * M + Eigen::MatrixXd::Identity(4, 4);
  Eigen::VectorXd q(4);
  q << 1, -2, 0.5, 3;
  Eigen::MatrixXd A(2, 4);
  A << 1, 1, 1, 1, 1, -1, 0, 2;
  Eigen::VectorXd b(2);
  b << 1, 0.5;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(6, 6);
  K.topLeftCorner(4, 4) = P;
  K.topRightCorner(4, 2) = A.transpose();
  K.bottomLeftCorner(2, 4) = A;
  Eigen::VectorXd rhs(6);
  rhs << -q, b;
  const Eigen::VectorXd sol = K.lu().solve(rhs);

  ConvexProblem prob(4);
  prob.add_hessian(P);
  prob.add_linear(q);
  prob.add_equalities(A, b);
  const ConvexResult r = prob.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_LT((r.x - sol.head(4)).norm(), 1e-6);
  EXPECT_NEAR(r.objective, 0.5 * sol.head(4).dot(P * sol.head(4)) + q.dot(sol.head(4)), 1e-6);
  EXPECT_GE(r.iterations, 0);  // an equality-constrained QP may finish in the initial KKT solve
}

TEST(Convex, InequalityQpSatisfiesKkt) {
  // min |x - p|^2 / 2 over the box [0,1]^3 plus x0 + x1 + x2 <= 1.2: check KKT conditions
  // (stationarity with nonnegative multipliers, complementarity) and compare with brute force.
  const Eigen::VectorXd p = Eigen::Vector3d(0.9, 0.8, -0.3);  // dynamic like r.x (a fixed-size p in
  // r.x - p makes GCC 12 warn about 8-wide loads on a dead path)
  ConvexProblem prob(3);
  for (int i = 0; i < 3; ++i) prob.add_hessian_entry(i, i, 1.0);
  prob.add_linear(-p);
  for (int i = 0; i < 3; ++i) prob.add_bounds(i, 0.0, 1.0);
  prob.add_range({{0, 1.0}, {1, 1.0}, {2, 1.0}}, -INFINITY, 1.2);
  const ConvexResult r = prob.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  const Eigen::MatrixXd A = Eigen::MatrixXd(prob.constraint_matrix());
  const Eigen::VectorXd b = prob.rhs();
  // Primal feasibility, dual feasibility, stationarity P x + q + A' z = 0, complementarity.
  EXPECT_LE((A * r.x - b).maxCoeff(), 1e-7);
  EXPECT_GE(r.z.minCoeff(), -1e-9);
  EXPECT_LT((r.x - p + A.transpose() * r.z).norm(), 1e-6);
  EXPECT_LT(std::abs(r.z.dot(b - A * r.x)), 1e-6);
  // Analytic: x2 = 0, x0 + x1 = 1.2 with x0 - 0.9 = x1 - 0.8 -> x0 = 0.65, x1 = 0.55.
  EXPECT_NEAR(r.x(0), 0.65, 1e-6);
  EXPECT_NEAR(r.x(1), 0.55, 1e-6);
  EXPECT_NEAR(r.x(2), 0.0, 1e-6);
  // Brute force over a grid of feasible points: nothing better.
  double best = 1e9;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j)
      for (int k = 0; k <= 40; ++k) {
        const Eigen::Vector3d x(i / 40.0, j / 40.0, k / 40.0);
        if (x.sum() <= 1.2) best = std::min(best, 0.5 * (x - p).squaredNorm());
      }
  EXPECT_LE(0.5 * (r.x - p).squaredNorm(), best + 1e-9);
}

TEST(Convex, SocpMatchesAnalytic) {
  // min c'x s.t. |x| <= 1 in R^3 -> x = -c / |c|, objective -|c|.
  const Eigen::Vector3d c(1.0, -2.0, 0.5);
  ConvexProblem prob(3);
  prob.add_linear(c);
  prob.add_norm_constraint(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0);
  const ConvexResult r = prob.solve();
  ASSERT_EQ(r.status, Status::Solved) << r.message;
  EXPECT_LT((r.x + c.normalized()).norm(), 1e-6);
  EXPECT_NEAR(r.objective, -c.norm(), 1e-6);

  // Projection of a point onto a cone |(x0, x1)| <= x2 (closed form), QP + SOC.
  const Eigen::Vector3d v(2.0, 1.0, 0.5);
  ConvexProblem proj(3);
  for (int i = 0; i < 3; ++i) proj.add_hessian_entry(i, i, 1.0);
  proj.add_linear(-v);
  Eigen::MatrixXd F(2, 3);
  F << 1, 0, 0, 0, 1, 0;
  proj.add_norm_constraint(F, Eigen::Vector2d::Zero(), Eigen::Vector3d(0, 0, 1), 0.0);
  const ConvexResult rp = proj.solve();
  ASSERT_EQ(rp.status, Status::Solved) << rp.message;
  const double nu = std::hypot(v(0), v(1)), t = v(2);
  const double a = (nu + t) / 2.0;  // projection onto the second-order cone
  const Eigen::Vector3d expected(a * v(0) / nu, a * v(1) / nu, a);
  EXPECT_LT((rp.x - expected).norm(), 1e-6);
}

TEST(Convex, InfeasibleProblemReportsInfeasible) {
  ConvexProblem prob(2);
  prob.add_hessian_entry(0, 0, 1.0);
  prob.add_hessian_entry(1, 1, 1.0);
  prob.add_bounds(0, 1.0, 2.0);
  prob.add_range({{0, 1.0}, {1, 1.0}}, -INFINITY, 0.0);
  prob.add_bounds(1, 0.5, 3.0);
  const ConvexResult r = prob.solve();
  EXPECT_EQ(r.status, Status::Infeasible) << r.message;
}

TEST(Convex, SparseAndDenseBuildersAgree) {
  ConvexProblem prob(3);
  prob.add_hessian_entry(0, 1, 0.5);  // P(0,1) = P(1,0) = 0.5
  for (int i = 0; i < 3; ++i) prob.add_hessian_entry(i, i, 2.0);
  const Eigen::MatrixXd Pu = Eigen::MatrixXd(prob.hessian_upper());
  EXPECT_DOUBLE_EQ(Pu(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(Pu(1, 0), 0.0);
  prob.add_equalities(Eigen::MatrixXd::Ones(1, 3), Eigen::VectorXd::Ones(1));
  prob.add_equalities(Eigen::MatrixXd::Identity(1, 3), Eigen::VectorXd::Zero(1));
  ASSERT_EQ(prob.cones().size(), 1u);  // merged
  EXPECT_EQ(prob.cones()[0].dim, 2);
}

TEST(Convex, BadInputThrowsNamingField) {
  ConvexProblem prob(2);
  try {
    prob.add_hessian_entry(0, 5, 1.0);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "convex.hessian.col");
  }
  EXPECT_THROW(prob.add_bounds(0, 2.0, 1.0), InvalidInput);
  EXPECT_THROW(prob.add_equalities(Eigen::MatrixXd::Ones(2, 2), Eigen::VectorXd::Ones(3)), InvalidInput);
  EXPECT_THROW(ConvexProblem(0), InvalidInput);
}

TEST(Convex, MaxIterationsReported) {
  ConvexProblem prob(3);
  const Eigen::Vector3d c(1.0, -2.0, 0.5);
  prob.add_linear(c);
  prob.add_norm_constraint(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0);
  ConvexSettings s;
  s.max_iter = 1;
  EXPECT_EQ(prob.solve(s).status, Status::MaxIterations);
}
