#pragma once
// The generic augmented-Lagrangian layer for inequality constraints c_j >= 0, in the
// Powell-Hestenes-Rockafellar form (seed (2.24)-(2.26), the multiplier kept >= 0):
//   phi_j(c) = (max(0, lambda_j - mu_j c)^2 - lambda_j^2) / (2 mu_j),
//   lambda_j <- max(0, lambda_j - mu_j c),  mu_j <- min(mu_j scale, mu_max) while c < -tol.
// It owns the multipliers and penalties of every constraint slot and knows nothing of what the
// constraints are: the problem-specific stages (the planner's obstacle, floor, input and tension
// constraints, slung/plan/planner.hpp) lay their slots out and evaluate c.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace slung::solver {

class AlMultipliers {
 public:
  std::vector<double> lambda;  // >= 0, one per constraint slot
  std::vector<double> mu;      // > 0

  void resize(std::size_t n) {
    lambda.resize(n);
    mu.resize(n);
  }
  std::size_t size() const { return lambda.size(); }
  /// lambda = 0, mu = mu0 on every slot.
  void reset(double mu0) {
    std::fill(lambda.begin(), lambda.end(), 0.0);
    std::fill(mu.begin(), mu.end(), mu0);
  }

  /// The PHR term of value c for multiplier lam and penalty m.
  static double phi(double c, double lam, double m) {
    const double a = std::max(0.0, lam - m * c);
    return (a * a - lam * lam) / (2.0 * m);
  }
  double phi(std::size_t j, double c) const { return phi(c, lambda[j], mu[j]); }
  /// lambda_j - mu_j c: the term is active (nonzero gradient -weight dc) when this is > 0.
  double weight(std::size_t j, double c) const { return lambda[j] - mu[j] * c; }
  /// phi_j >= -lambda_j^2 / (2 mu_j) for every c.
  double lower_bound(std::size_t j) const { return -(lambda[j] * lambda[j]) / (2.0 * mu[j]); }
  /// The multiplier update and, while c violates the tolerance, the penalty growth.
  void update(std::size_t j, double c, double tol, double scale, double mu_max) {
    lambda[j] = std::max(0.0, lambda[j] - mu[j] * c);
    if (c < -tol) mu[j] = std::min(mu[j] * scale, mu_max);
  }
};

}  // namespace slung::solver
