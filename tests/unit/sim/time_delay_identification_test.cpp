// Identification of the horizontal delay gamma_h of the time-delay model (slung/model/time_delay.hpp,
// seed (2.5)-(2.8), (2.11)) against the truth model's flight controller, and the open-loop comparison
// of the time-delay and first-order models with the truth (seed Table 2.2). docs/model_time_delay.md.
//
// Experiment (like the seed's circular flights): from hover with the load, a desired force vector
// F_des = [A e(t) cos(w t), A e(t) sin(w t), (m_M + m_L) g] with A = 0.15 (m_M + m_L) g (tilt ~8.5 deg),
// e(t) a smoothstep from 0 to 1 over the first second, periods 5, 7.5, 10 s, 20 s each, commanded at
// 100 Hz. The truth (rigid cable, 1 kHz, default flight controller: 20 ms setpoint delay, 500 Hz)
// gets setpoint_from_tilt(|F_des|, tilt of F_des, yaw 0); the time-delay model gets F_des; the
// first-order model (seed A_h, B_h) gets [|F_des|, tilt of F_des]. Both models run open loop (RK4,
// 10 ms, from the same rest state) and are compared with the truth's delivered force f R e3 and tilt
// in the middle of every 10 ms hold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/sim/truth_model.hpp"

namespace slung::sim {
namespace {

constexpr double kRad2Deg = 180.0 / kPi;
constexpr double kDt = 0.01;        // [s] command / model step
constexpr double kDuration = 20.0;  // [s] per period
const double kPeriods[3] = {5.0, 7.5, 10.0};

struct Flight {
  double period = 0.0;
  std::vector<Vec3> F_des;        // [N] command held over [k dt, (k+1) dt)
  std::vector<Vec3> F_truth;      // [N] truth f R e3 at the middle of the hold, (k + 1/2) dt
  std::vector<Eigen::Vector2d> tilt_truth;   // [rad] truth (roll~, pitch~) at (k + 1/2) dt
  std::vector<Eigen::Vector2d> tilt_des;     // [rad] tilt of F_des[k]
  std::vector<Eigen::Vector2d> tilt_truth_1k;  // [rad] truth tilt at every 1 ms truth step (for (2.11))
};

Eigen::Vector2d tilt_of(const Vec3& F) {
  Eigen::Vector2d t;
  model::roll_pitch_from_direction(F.normalized(), t.x(), t.y());
  return t;
}

Flight fly_truth(double period) {
  SimulationSettings set;
  TruthParams p;
  SlungTruthModel truth(p, AttitudeControllerParams{}, set);
  truth.reset(TruthState::at_rest(Vec3(0, 0, 2), p.cable_length, 0.0), truth.hover_setpoint(0.0));
  const double mg = (p.mass_vehicle + p.mass_load) * p.gravity, A = 0.15 * mg, w = 2 * kPi / period;
  const int per = static_cast<int>(std::lround(kDt / truth.dt()));
  const int n = static_cast<int>(std::lround(kDuration / kDt));
  Flight fl;
  fl.period = period;
  for (int k = 0; k < n; ++k) {
    const double t = k * kDt, s = std::min(t, 1.0), e = s * s * (3.0 - 2.0 * s);
    const Vec3 F(A * e * std::cos(w * t), A * e * std::sin(w * t), mg);
    const Eigen::Vector2d td = tilt_of(F);
    truth.command(truth.time(), setpoint_from_tilt(F.norm(), td.x(), td.y(), 0.0));
    for (int i = 0; i < per; ++i) {
      truth.step();
      Eigen::Vector2d tt;
      tilt_from_attitude(truth.state().attitude, tt.x(), tt.y());
      fl.tilt_truth_1k.push_back(tt);
      if (i == per / 2 - 1) {  // after half of the hold
        fl.F_truth.push_back(MultirotorBody::thrust_vector(truth.state().attitude, truth.actuation().thrust));
        fl.tilt_truth.push_back(tt);
      }
    }
    fl.F_des.push_back(F);
    fl.tilt_des.push_back(td);
  }
  return fl;
}

const std::vector<Flight>& flights() {
  static const std::vector<Flight> f = [] {
    std::vector<Flight> v;
    for (double T : kPeriods) v.push_back(fly_truth(T));
    return v;
  }();
  return f;
}

// Sums of squared errors over the samples of one flight: horizontal force (x and y) and tilt (roll~
// and pitch~); RMSE = sqrt(sum / (2 n)).
struct Errors {
  double force_sq = 0.0, tilt_sq = 0.0;
  int n = 0;
  void add(const Errors& o) {
    force_sq += o.force_sq;
    tilt_sq += o.tilt_sq;
    n += o.n;
  }
  double force_rmse() const { return std::sqrt(force_sq / (2.0 * n)); }          // [N]
  double tilt_rmse_deg() const { return std::sqrt(tilt_sq / (2.0 * n)) * kRad2Deg; }  // [deg]
};

Errors time_delay_errors(const Flight& fl, double delay) {
  model::TimeDelayParams p;
  p.delay = delay;
  const model::SlungTimeDelay m(p);
  model::TimeDelayState x = m.rest_state(Vec3(0, 0, 2)), next, mid;
  Errors e;
  for (size_t k = 0; k < fl.F_des.size(); ++k) {
    const model::TimeDelayInput u = fl.F_des[k];
    m.step(x, u, 0.5 * kDt, mid);
    m.step(x, u, kDt, next);
    x = next;
    // Compared in the middle of the hold, where the output is continuous: the feedthrough -u jumps
    // at every command, and sampling it at an end of the hold would bias gamma_h by -+ kDt / 2.
    const Vec3 F = model::SlungTimeDelay::force(mid, u);
    e.force_sq += (F - fl.F_truth[k]).head<2>().squaredNorm();
    e.tilt_sq += (tilt_of(F) - fl.tilt_truth[k]).squaredNorm();
    ++e.n;
  }
  return e;
}

Errors first_order_errors(const Flight& fl, const model::FirstOrderParams& p = {}) {
  const model::SlungFirstOrder m{p};
  model::State x = m.rest_state(Vec3(0, 0, 2)), next, mid;
  Errors e;
  for (size_t k = 0; k < fl.F_des.size(); ++k) {
    const model::Input u(fl.F_des[k].norm(), fl.tilt_des[k].x(), fl.tilt_des[k].y());
    m.step(x, u, 0.5 * kDt, mid);
    m.step(x, u, kDt, next);
    x = next;
    const Eigen::Vector2d tilt(mid(model::Idx::roll), mid(model::Idx::pitch));
    const Vec3 F = u(0) * model::thrust_direction(tilt.x(), tilt.y());
    e.force_sq += (F - fl.F_truth[k]).head<2>().squaredNorm();
    e.tilt_sq += (tilt - fl.tilt_truth[k]).squaredNorm();
    ++e.n;
  }
  return e;
}

// Seed (2.11): sum over the 1 kHz truth samples of |roll~ - roll~_des(t - t_d)| + |pitch~ - ...|
// with the held 100 Hz command; returned as the mean per sample and angle [rad].
double seed_delay_metric(const Flight& fl, double td) {
  const double h = kDt / 10.0;
  double sum = 0.0;
  for (size_t i = 0; i < fl.tilt_truth_1k.size(); ++i) {
    const double t = (static_cast<double>(i) + 1.0) * h - td;
    const long k = static_cast<long>(std::floor(t / kDt + 1e-9));
    const Eigen::Vector2d des = k < 0 ? Eigen::Vector2d::Zero() : fl.tilt_des[static_cast<size_t>(k)];
    sum += (fl.tilt_truth_1k[i] - des).cwiseAbs().sum();
  }
  return sum / (2.0 * static_cast<double>(fl.tilt_truth_1k.size()));
}

struct Identified {
  double delay = 0.0;   // [s] argmin of the pooled horizontal-force RMSE
  double rmse = 0.0;    // [N] at the argmin
};

// Grid search over [lo, hi] with step d (1 ms).
Identified identify(double lo, double hi, double d) {
  Identified best{0.0, 1e300};
  for (double g = lo; g <= hi + 1e-12; g += d) {
    Errors all;
    for (const Flight& fl : flights()) all.add(time_delay_errors(fl, g));
    if (all.force_rmse() < best.rmse) best = {g, all.force_rmse()};
  }
  return best;
}

// Fast check (~1 s): the default constant is the identified optimum to the grid's 1 ms, and the
// fit is meaningful (the pooled horizontal-force error is a few % of the 3.9 N amplitude).
TEST(TimeDelayIdentification, DefaultDelayIsTheIdentifiedOptimum) {
  const Identified id = identify(0.08, 0.16, 0.001);
  std::printf("[time-delay id] gamma_h = %.3f s (default %.3f s), horizontal force RMSE %.4f N\n", id.delay,
              model::kDefaultHorizontalDelay, id.rmse);
  EXPECT_NEAR(id.delay, model::kDefaultHorizontalDelay, 0.0015);
  EXPECT_LT(id.rmse, 0.1);
  EXPECT_GT(id.delay, 0.081);  // an interior minimum, not the grid's end
  EXPECT_LT(id.delay, 0.159);
}

// The whole identification and the comparison table (docs/model_time_delay.md); prints only.
// Run: ./build/tests/test_sim --gtest_also_run_disabled_tests --gtest_filter='*TimeDelayIdentification*'
TEST(TimeDelayIdentification, DISABLED_PrintIdentificationAndRmseTable) {
  std::printf("gamma[s]  force RMSE[N] per period 5/7.5/10 | pooled | tilt RMSE[deg] pooled | seed (2.11) mean |e|[deg]\n");
  double best_f = 1e300, best_f_g = 0, best_t = 1e300, best_t_g = 0, best_s = 1e300, best_s_g = 0;
  double best_s_per[3] = {1e300, 1e300, 1e300}, best_s_per_g[3] = {0, 0, 0};
  double best_f_per[3] = {1e300, 1e300, 1e300}, best_f_per_g[3] = {0, 0, 0};
  for (int i = 0; i <= 200; ++i) {
    const double g = 0.05 + 0.001 * i;
    Errors all, per[3];
    double seed = 0.0;
    for (int j = 0; j < 3; ++j) {
      per[j] = time_delay_errors(flights()[j], g);
      all.add(per[j]);
      if (per[j].force_rmse() < best_f_per[j]) {
        best_f_per[j] = per[j].force_rmse();
        best_f_per_g[j] = g;
      }
      const double s = seed_delay_metric(flights()[j], g);
      seed += s / 3.0;
      if (s < best_s_per[j]) {
        best_s_per[j] = s;
        best_s_per_g[j] = g;
      }
    }
    if (all.force_rmse() < best_f) best_f = all.force_rmse(), best_f_g = g;
    if (all.tilt_rmse_deg() < best_t) best_t = all.tilt_rmse_deg(), best_t_g = g;
    if (seed < best_s) best_s = seed, best_s_g = g;
    if (i % 10 == 0)
      std::printf("%.3f  %.4f %.4f %.4f | %.4f | %.4f | %.4f\n", g, per[0].force_rmse(), per[1].force_rmse(),
                  per[2].force_rmse(), all.force_rmse(), all.tilt_rmse_deg(), seed * kRad2Deg);
  }
  std::printf("argmin force RMSE: %.3f s (%.4f N); argmin tilt RMSE: %.3f s (%.4f deg); "
              "seed (2.11) pure delay: %.3f s (%.4f deg), per period 5/7.5/10: %.3f %.3f %.3f s\n",
              best_f_g, best_f, best_t_g, best_t, best_s_g, best_s * kRad2Deg, best_s_per_g[0], best_s_per_g[1],
              best_s_per_g[2]);
  std::printf("argmin force RMSE per period 5/7.5/10: %.3f %.3f %.3f s\n", best_f_per_g[0], best_f_per_g[1],
              best_f_per_g[2]);
  std::printf("\nopen-loop RMSE vs truth at gamma_h = %.3f s\n", model::kDefaultHorizontalDelay);
  std::printf("period[s] | time-delay: F_xy[N] tilt[deg] | first-order: F_xy[N] tilt[deg]\n");
  Errors td_all, fo_all;
  for (const Flight& fl : flights()) {
    const Errors td = time_delay_errors(fl, model::kDefaultHorizontalDelay), fo = first_order_errors(fl);
    td_all.add(td);
    fo_all.add(fo);
    std::printf("%.1f | %.4f %.4f | %.4f %.4f\n", fl.period, td.force_rmse(), td.tilt_rmse_deg(), fo.force_rmse(),
                fo.tilt_rmse_deg());
  }
  std::printf("all | %.4f %.4f | %.4f %.4f\n", td_all.force_rmse(), td_all.tilt_rmse_deg(), fo_all.force_rmse(),
              fo_all.tilt_rmse_deg());
  // The first-order model refitted to this truth with unit static gain (A_h = -B_h = -1/tau): the
  // seed's A_h, B_h have gain 1.0095, the truth's cascade has gain 1.
  double best_tau = 0.0, best_fo = 1e300;
  for (double tau = 0.08; tau <= 0.16 + 1e-12; tau += 0.0005) {
    model::FirstOrderParams p;
    p.a = -1.0 / tau;
    p.b = 1.0 / tau;
    Errors all;
    for (const Flight& fl : flights()) all.add(first_order_errors(fl, p));
    if (all.force_rmse() < best_fo) best_fo = all.force_rmse(), best_tau = tau;
  }
  model::FirstOrderParams refit;
  refit.a = -1.0 / best_tau;
  refit.b = 1.0 / best_tau;
  for (const Flight& fl : flights()) {
    const Errors fo = first_order_errors(fl, refit);
    std::printf("first-order refit (tau %.4f s, gain 1), period %.1f: F_xy %.4f N, tilt %.4f deg\n", best_tau,
                fl.period, fo.force_rmse(), fo.tilt_rmse_deg());
  }
  {
    Errors all;
    for (const Flight& fl : flights()) all.add(first_order_errors(fl, refit));
    std::printf("first-order refit, all: F_xy %.4f N, tilt %.4f deg\n", all.force_rmse(), all.tilt_rmse_deg());
  }
  double sig_f = 0.0, sig_t = 0.0;
  int n = 0;
  for (const Flight& fl : flights())
    for (size_t k = 0; k < fl.F_truth.size(); ++k, ++n) {
      sig_f += fl.F_truth[k].head<2>().squaredNorm();
      sig_t += fl.tilt_truth[k].squaredNorm();
    }
  std::printf("signal RMS: F_xy %.3f N, tilt %.3f deg\n", std::sqrt(sig_f / (2.0 * n)),
              std::sqrt(sig_t / (2.0 * n)) * kRad2Deg);
}

}  // namespace
}  // namespace slung::sim
