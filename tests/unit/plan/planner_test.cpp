#include "slung/plan/planner.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "slung/control/reference.hpp"
#include "slung/core/error.hpp"
#include "slung/core/random.hpp"
#include "slung/geometry/minkowski.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/sim/single.hpp"

using namespace slung;
using namespace slung::plan;
using model::Idx;

namespace {

Scenario free_scenario() {
  Scenario sc;
  sc.vehicle.thrust_min = 0.0;
  sc.vehicle.thrust_max = 2.0 * (sc.vehicle.mass + sc.load.mass) * sc.gravity;
  sc.start_load = Vec3(0, 0, 1.5);
  sc.goal_load = Vec3(0, 0, 1.5);
  sc.planner.time_budget_s = 10.0;
  sc.planner.inner_tol = 1e-9;
  sc.planner.max_inner_iter = 100;
  return sc;
}

Scenario load_example(const std::string& name) {
  Scenario sc = io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/" + name);
  sc.planner.time_budget_s = 10.0;  // tests check outcomes, not speed (see bench/)
  return sc;
}

}  // namespace

// Near hover and without active constraints, the AL-iLQR solution equals the finite-horizon LQR
// solution of the model linearized at hover (the difference is second order in the offset).
TEST(Planner, AgreesWithLqrNearHover) {
  const Scenario sc = free_scenario();
  Planner planner(sc);
  const auto& m = planner.model();
  const int N = sc.planner.horizon;
  const double dt = sc.planner.dt;
  const model::State xf = m.rest_state(sc.goal_load);
  const model::Input ud = m.hover_input();
  model::StateMatrix A;
  model::InputMatrix B;
  model::State tmp;
  m.step_jacobians(xf, ud, dt, tmp, A, B);
  model::State Q, L;
  model::Input R;
  for (int i = 0; i < model::kNx; ++i) { Q(i) = sc.planner.q_diag[i] * dt; L(i) = sc.planner.l_diag[i]; }
  for (int i = 0; i < model::kNu; ++i) R(i) = sc.planner.r_diag[i] * dt;
  std::vector<InputStateMatrix> K(N);
  model::StateMatrix P = L.asDiagonal();
  for (int k = N - 1; k >= 0; --k) {
    const InputSquare H = InputSquare(R.asDiagonal()) + B.transpose() * P * B;
    K[k] = -H.llt().solve(B.transpose() * P * A);
    const model::StateMatrix Acl = A + B * K[k];
    P = model::StateMatrix(Q.asDiagonal()) + A.transpose() * P * Acl;
    P = 0.5 * (P + P.transpose()).eval();
  }
  for (double scale : {1.0, 0.5}) {
    model::State dx0 = model::State::Zero();
    dx0.segment<3>(Idx::xL) = scale * Vec3(0.04, -0.03, 0.02);
    dx0(Idx::roll) = scale * 0.02;
    const model::State x0 = xf + dx0;
    const Plan p = planner.plan(x0, sc.goal_load);
    ASSERT_EQ(p.info.status, Status::Solved) << p.info.message;
    model::State dx = dx0;
    double err = 0.0, mag = 0.0;
    for (int k = 0; k < N; ++k) {
      const model::Input du = K[k] * dx;
      err = std::max(err, (p.u[k] - ud - du).norm());
      mag = std::max(mag, du.norm());
      dx = A * dx + B * du;
    }
    EXPECT_LT(err, 0.05 * mag) << "scale " << scale;
  }
}

// After the AL loop every planner constraint holds at the nodes and between them, and the
// independent dense check of the true geometry passes.
TEST(Planner, ConstraintsHoldAfterAugmentedLagrangian) {
  for (const char* name : {"gap.yaml", "zigzag.yaml"}) {
    const Scenario sc = load_example(name);
    Planner planner(sc);
    const Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
    EXPECT_LE(p.info.max_violation, sc.planner.constraint_tol) << name << ": " << p.info.message;
    EXPECT_LE(planner.max_violation(p.x, p.u), sc.planner.constraint_tol);
    const auto ref = control::make_reference(planner.model(), p, 0.01);
    const Trajectory tr = sim::to_trajectory(planner.model(), 0.0, ref.dt, ref.x, ref.u);
    const sim::SingleCheck chk = sim::check_single(sc, tr);
    EXPECT_TRUE(chk.ok) << name << ": " << chk.failure;
    // It moved toward the goal through the obstacles (not stuck at the start).
    EXPECT_LT((tr.load_position.back() - sc.goal_load).norm(), 0.5) << name;
  }
}

// Status is never `solved` when a constraint is violated: an impossible requirement (goal beyond
// a wall that cannot be passed in the horizon) ends in another status.
TEST(Planner, NeverSolvedWhenViolated) {
  Scenario sc = load_example("gap.yaml");
  sc.planner.max_outer_iter = 2;  // stop the AL loop early: violations remain
  sc.planner.max_inner_iter = 3;
  Planner planner(sc);
  const Plan p = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  if (p.info.max_violation > sc.planner.constraint_tol) {
    EXPECT_NE(p.info.status, Status::Solved);
  }
  EXPECT_GT(p.info.max_violation, sc.planner.constraint_tol) << "the early stop should leave violations";
}

TEST(Planner, WarmStartConvergesFasterThanCold) {
  const Scenario sc = load_example("gap.yaml");
  Planner planner(sc);
  const Plan cold = planner.plan(planner.model().rest_state(sc.start_load), sc.goal_load);
  const auto ref = control::make_reference(planner.model(), cold, 0.01);
  model::State x;
  model::Input u;
  ref.sample(0.1, x, u);
  const Plan warm = planner.plan(x, sc.goal_load, 0.1, &cold);
  EXPECT_EQ(warm.info.status, Status::Solved) << warm.info.message;
  EXPECT_LT(warm.info.iterations, cold.info.iterations);
}

// The multipliers travel with the plan: warm-starting from an older plan (after an unrelated
// solve) gives exactly the same solve as warm-starting right after it.
TEST(Planner, WarmStartUsesThePlansOwnMultipliers) {
  const Scenario sc = load_example("gap.yaml");
  Planner a(sc), b(sc);
  const model::State x0 = a.model().rest_state(sc.start_load);
  const Plan cold_a = a.plan(x0, sc.goal_load);
  const Plan cold_b = b.plan(x0, sc.goal_load);
  ASSERT_EQ(cold_a.multipliers.size(), cold_a.penalties.size());
  ASSERT_FALSE(cold_a.multipliers.empty());
  const auto ref = control::make_reference(a.model(), cold_a, 0.01);
  model::State x;
  model::Input u;
  ref.sample(0.1, x, u);
  const Plan warm_a = a.plan(x, sc.goal_load, 0.1, &cold_a);
  (void)b.plan(b.model().rest_state(Vec3(0.5, 0.0, 1.3)), Vec3(5.0, 0.5, 1.3));  // unrelated solve
  const Plan warm_b = b.plan(x, sc.goal_load, 0.1, &cold_b);
  EXPECT_EQ(warm_a.info.iterations, warm_b.info.iterations);
  EXPECT_EQ(warm_a.info.cost, warm_b.info.cost);
  EXPECT_EQ(warm_a.info.status, Status::Solved) << warm_a.info.message;
}

// Safety constraint gradients (with inter-node states) against finite differences.
TEST(SafetyModel, StateConstraintGradientsMatchFiniteDifferences) {
  const Scenario sc = load_example("gap.yaml");
  for (auto method : {MinkowskiMethod::TraceMin, MinkowskiMethod::Directional}) {
    PlannerSettings ps = sc.planner;
    ps.minkowski = method;
    SafetyModel safety(sc, ps);
    model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
    model::State x = m.rest_state(Vec3(2.8, 0.1, 1.2));
    x.segment<3>(Idx::q) = Vec3(0.4, 0.1, 1.1).normalized() * 1.2;
    x(Idx::roll) = 0.1;
    x(Idx::pitch) = -0.2;
    const int n = safety.num_state();
    std::vector<double> c(n), cp(n), cm(n);
    std::vector<model::State> g(n);
    safety.state_constraints(x, c.data(), g.data());
    for (int i = 0; i < model::kNx; ++i) {
      model::State xp = x, xm = x;
      xp(i) += 1e-6;
      xm(i) -= 1e-6;
      safety.state_constraints(xp, cp.data(), nullptr);
      safety.state_constraints(xm, cm.data(), nullptr);
      for (int j = 0; j < n; ++j) {
        const double fd = (cp[j] - cm[j]) / 2e-6;
        EXPECT_NEAR(g[j](i), fd, 1e-5 * (1 + std::abs(fd))) << "constraint " << j << " state " << i;
      }
    }
    model::Input u(20, 0.3, -0.2);
    double cu[3], cup[3], cum[3];
    model::Input gu[3];
    safety.input_constraints(u, cu, gu);
    for (int i = 0; i < 3; ++i) {
      model::Input up = u, um = u;
      up(i) += 1e-6;
      um(i) -= 1e-6;
      safety.input_constraints(up, cup, nullptr);
      safety.input_constraints(um, cum, nullptr);
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(gu[j](i), (cup[j] - cum[j]) / 2e-6, 1e-6);
    }
  }
}

// The time-delay model's constraints: the vehicle axis along the delivered force (so the vehicle's
// constraints depend on the input too) and its stage block, against finite differences in x and u.
TEST(SafetyModel, TimeDelayConstraintGradientsMatchFiniteDifferences) {
  Scenario sc = load_example("gap.yaml");
  sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
  sc.vehicle.max_tilt = 0.35;  // so that the random forces below reach the tilt cones' active side
  const model::SlungTimeDelay m = model::SlungTimeDelay::from(sc);
  const ModelThrustAxis<model::SlungTimeDelay> axis(m);
  Random rng(11);
  for (auto method : {MinkowskiMethod::TraceMin, MinkowskiMethod::Directional}) {
    PlannerSettings ps = sc.planner;
    ps.minkowski = method;
    SafetyModel safety(sc, ps, &axis);
    EXPECT_TRUE(safety.input_dependent());
    const int n = safety.num_state();
    std::vector<double> c(n), cp(n), cm(n);
    std::vector<model::State> g(n);
    std::vector<model::Input> gu(n);
    for (int trial = 0; trial < 20; ++trial) {
      model::State x = m.rest_state(Vec3(rng.uniform(2.4, 3.6), rng.uniform(-0.3, 0.3), rng.uniform(1.0, 1.6)));
      x.segment<3>(Idx::q) = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 1.0).normalized() * 1.2;
      x.segment<3>(Idx::vL) = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5));
      x.segment<3>(Idx::w) = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      x(model::TdIdx::Fx) = rng.uniform(-8, 8);
      x(model::TdIdx::Fy) = rng.uniform(-8, 8);
      const model::Input u(rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(18, 34));
      safety.state_constraints(x, &u, c.data(), g.data(), gu.data());
      for (int i = 0; i < model::kNx; ++i) {
        model::State xp = x, xm = x;
        xp(i) += 1e-6;
        xm(i) -= 1e-6;
        safety.state_constraints(xp, &u, cp.data(), nullptr, nullptr);
        safety.state_constraints(xm, &u, cm.data(), nullptr, nullptr);
        for (int j = 0; j < n; ++j) {
          const double fd = (cp[j] - cm[j]) / 2e-6;
          EXPECT_NEAR(g[j](i), fd, 1e-5 * (1 + std::abs(fd))) << "constraint " << j << " state " << i;
        }
      }
      for (int i = 0; i < 3; ++i) {
        model::Input up = u, um = u;
        up(i) += 1e-6;
        um(i) -= 1e-6;
        safety.state_constraints(x, &up, cp.data(), nullptr, nullptr);
        safety.state_constraints(x, &um, cm.data(), nullptr, nullptr);
        for (int j = 0; j < n; ++j) {
          const double fd = (cp[j] - cm[j]) / 2e-6;
          EXPECT_NEAR(gu[j](i), fd, 1e-5 * (1 + std::abs(fd))) << "constraint " << j << " input " << i;
        }
      }
      // The stage block: u_z >= f_min, |u| <= f_max, tilt(u), |F| <= f_max, tilt(F), tension.
      constexpr int K = SafetyModel::kTimeDelayStage;
      double s[K], sp[K], sm[K];
      model::State sgx[K];
      model::Input sgu[K];
      safety.time_delay_stage(x, u, s, sgx, sgu);
      for (int i = 0; i < model::kNx + 3; ++i) {
        model::State xp = x, xm = x;
        model::Input up = u, um = u;
        if (i < model::kNx) {
          xp(i) += 1e-6;
          xm(i) -= 1e-6;
        } else {
          up(i - model::kNx) += 1e-6;
          um(i - model::kNx) -= 1e-6;
        }
        safety.time_delay_stage(xp, up, sp, nullptr, nullptr);
        safety.time_delay_stage(xm, um, sm, nullptr, nullptr);
        for (int j = 0; j < K; ++j) {
          const double fd = (sp[j] - sm[j]) / 2e-6;
          const double an = i < model::kNx ? sgx[j](i) : sgu[j](i - model::kNx);
          EXPECT_NEAR(an, fd, 1e-6 * (1 + std::abs(fd))) << "stage constraint " << j << " variable " << i;
        }
      }
      // The tension slot is the model's own tension.
      EXPECT_NEAR(s[5] * sc.load.mass * sc.gravity + sc.planner.min_tension_ratio * sc.load.mass * sc.gravity,
                  m.tension(x, u), 1e-9);
    }
  }
}

// The time-delay model built in code: a delay too short for the planner's step (RK4 unstable on
// the Pade pole) is rejected by the planner itself, naming the key.
TEST(Planner, TimeDelayRejectsADelayBelowItsStep) {
  Scenario sc = load_example("gap.yaml");
  sc.vehicle.attitude_model = AttitudeModel::TimeDelay;
  sc.vehicle.attitude_delay = 0.02;
  try {
    TimeDelayPlanner p(sc);
    FAIL() << "accepted a 0.02 s delay at dt 0.05 s";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), kAttitudeDelayKey);
  }
  sc.vehicle.attitude_delay = 0.04;
  EXPECT_NO_THROW(TimeDelayPlanner{sc});
}

// A planner built in code (not parsed) still rejects impossible settings, naming the key.
TEST(Planner, RejectsBadSettingsBuiltInCode) {
  Scenario sc = load_example("gap.yaml");
  for (const double substep : {0.0, -0.01, 0.2, std::nan("")}) {
    sc.planner.constraint_substep = substep;
    try {
      Planner p(sc);
      ADD_FAILURE() << "constraint_substep " << substep << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("planner.constraint_substep"), std::string::npos) << e.what();
    }
  }
}

// The far-field skip returns a lower bound that is positive only where the exact value is positive,
// for both Minkowski methods, random attitudes and cable directions, near and far from obstacles.
TEST(SafetyModel, FarFieldSkipIsALowerBound) {
  for (const char* example : {"zigzag.yaml", "gap.yaml"}) {
    for (const auto method : {MinkowskiMethod::Directional, MinkowskiMethod::TraceMin}) {
      const Scenario sc = load_example(example);
      SafetyModel safety(sc, sc.planner);
      safety.set_method(method);
      model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
      const int n = safety.num_state();
      std::vector<double> exact(n), skipped(n), zeros(n, 0.0);
      std::srand(3);
      int skips = 0;
      for (int trial = 0; trial < 2000; ++trial) {
        const Vec3 p = Vec3(3.0, 0, 1.5) + Vec3(3.0, 1.5, 1.2).cwiseProduct(Vec3::Random());
        model::State x = m.rest_state(p);
        x.segment<3>(Idx::q) = (Vec3(0, 0, 1) + 0.5 * Vec3::Random()).normalized() * 1.2;
        x(Idx::roll) = 0.8 * (std::rand() / double(RAND_MAX) - 0.5);
        x(Idx::pitch) = 0.8 * (std::rand() / double(RAND_MAX) - 0.5);
        safety.state_constraints(x, exact.data(), nullptr);
        safety.state_constraints(x, skipped.data(), nullptr, zeros.data(), trial % 2 ? 0.01 : 0.0);
        for (int j = 0; j < n; ++j) {
          EXPECT_LE(skipped[j], exact[j] + 1e-9) << example << " trial " << trial << " constraint " << j;
          if (skipped[j] != exact[j]) {
            EXPECT_GT(skipped[j], trial % 2 ? 0.01 : 0.0);
            ++skips;
          }
        }
      }
      EXPECT_GT(skips, 1000) << example << ": the bound should skip pairs away from the obstacles";
    }
  }
}

// The interval certificate is sound: whenever it says clear, every constraint of every state
// reached within the interval (RK4 substeps, and the step's continuous extension the planner
// constrains) is positive.
TEST(SafetyModel, IntervalCertificateIsSound) {
  const Scenario sc = load_example("gap.yaml");
  SafetyModel safety(sc, sc.planner);
  model::SlungFirstOrder m{model::FirstOrderParams::from(sc)};
  const int n = safety.num_state();
  std::vector<double> c(n);
  std::srand(11);
  int certified = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    model::State x = m.rest_state(Vec3(3, 0, 1.6) + Vec3(3.0, 1.0, 0.8).cwiseProduct(Vec3::Random()));
    // Every third state is inconsistent, as an estimate can be: |q| 5 % off the cable length and w
    // not perpendicular to q (the bound uses |q| as it is).
    const bool inconsistent = trial % 3 == 0;
    x.segment<3>(Idx::q) = (Vec3(0, 0, 1) + 0.6 * Vec3::Random()).normalized() * sc.cable.length *
                           (inconsistent ? (trial % 2 ? 1.05 : 0.95) : 1.0);
    x.segment<3>(Idx::vL) = 4.0 * Vec3::Random();
    Vec3 w = 2.0 * Vec3::Random();
    const Vec3 qn = x.segment<3>(Idx::q).normalized();
    x.segment<3>(Idx::w) = inconsistent ? w : Vec3(w - w.dot(qn) * qn);
    x(Idx::roll) = 0.5 * (std::rand() / double(RAND_MAX) - 0.5);
    x(Idx::pitch) = 0.5 * (std::rand() / double(RAND_MAX) - 0.5);
    const model::Input u(sc.vehicle.thrust_max * std::rand() / double(RAND_MAX), 0.6 * (std::rand() / double(RAND_MAX) - 0.5),
                         0.6 * (std::rand() / double(RAND_MAX) - 0.5));
    double lower = 0.0;
    if (!safety.certified_clear(x, u, sc.planner.dt, lower)) continue;
    ++certified;
    EXPECT_GT(lower, 0.0);
    double theta[10];
    model::State dense[10], next;
    for (int s = 1; s <= 10; ++s) theta[s - 1] = s / 10.0;
    m.step_dense(x, u, sc.planner.dt, 10, theta, next, dense);
    for (int s = 1; s <= 10; ++s) {
      model::State xs;
      m.step(x, u, sc.planner.dt * s / 10.0, xs);
      safety.state_constraints(xs, c.data(), nullptr);
      for (int j = 0; j < n; ++j) ASSERT_GT(c[j], 0.0) << "trial " << trial << " substep " << s << " constraint " << j;
      safety.state_constraints(dense[s - 1], c.data(), nullptr);
      for (int j = 0; j < n; ++j) ASSERT_GT(c[j], 0.0) << "trial " << trial << " dense " << s << " constraint " << j;
    }
  }
  EXPECT_GT(certified, 100) << "the certificate should apply to states away from the obstacles";
}
