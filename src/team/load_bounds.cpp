// Fig. 3.3 bounds (T_min, T_max, a_max, delta_max, theta_collision) for n vehicles.
// Derivation: docs/team_load.md, section "Bounds for n vehicles".
#include <cmath>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/team/load_trajectory.hpp"

namespace slung::team {

TeamBounds team_bounds(int n, double m_L, double g, double l, double delta_I, double beta_min) {
  if (n < 2) throw InvalidInput("vehicles.count", fmt::format("need at least 2 vehicles, got {}", n));
  if (!(m_L > 0.0)) throw InvalidInput("load.mass", fmt::format("must be > 0, got {}", m_L));
  if (!(g > 0.0)) throw InvalidInput("gravity", fmt::format("must be > 0, got {}", g));
  if (!(l > 0.0)) throw InvalidInput("cable.length", fmt::format("must be > 0, got {}", l));
  if (!(delta_I > 0.0)) throw InvalidInput("vehicles.min_separation", fmt::format("must be > 0, got {}", delta_I));
  TeamBounds b;
  b.vehicles = n;
  b.beta_min = beta_min;
  // Most upright formation (Fig. 3.3(a)): regular n-gon of side delta_I, circumradius R.
  b.hover_radius = delta_I / (2.0 * std::sin(M_PI / n));
  if (b.hover_radius >= l)
    throw InvalidInput("vehicles.min_separation",
                       fmt::format("{} vehicles {} m apart need a formation radius {:.3f} m >= cable.length {} m", n,
                                   delta_I, b.hover_radius, l));
  b.beta_max = std::acos(b.hover_radius / l);
  if (beta_min > 0.0 && beta_min < 0.5 * M_PI && !(beta_min < b.beta_max))  // the team, not the setting
    throw InvalidInput("vehicles.count",
                       fmt::format("{} vehicles {} m apart on {} m cables: even their most upright formation "
                                   "(radius {:.3f} m) holds the cables only {:.1f} deg above horizontal, below the "
                                   "minimum cable elevation {:.1f} deg; use fewer vehicles, a smaller "
                                   "vehicles.min_separation or longer cables",
                                   n, delta_I, l, b.hover_radius, b.beta_max * 180.0 / M_PI, beta_min * 180.0 / M_PI));
  if (!(beta_min > 0.0) || !(beta_min < b.beta_max))
    throw InvalidInput("team_planner.beta_min",
                       fmt::format("must be in (0, beta_max = {:.4f} rad), got {}", b.beta_max, beta_min));
  const double w = m_L * g / n;  // vertical share of each cable
  b.tension_min = w / std::sin(b.beta_max);
  b.tension_max = w / std::sin(beta_min);
  b.delta_max = l * std::cos(beta_min);
  const double chord = delta_I / (2.0 * b.delta_max);
  if (chord >= 1.0)
    throw InvalidInput("team_planner.beta_min",
                       fmt::format("vehicles at beta_min are only {:.3f} m from the load, less than half the "
                                   "separation {} m", b.delta_max, delta_I));
  b.theta_collision = 2.0 * std::asin(chord);
  // Fig. 3.3(b) generalised: n-1 leading vehicles at beta_min in a fan of angular pitch
  // theta_collision, symmetric about the acceleration direction; one trailing at beta_max.
  double lead = 0.0;
  for (int i = 0; i < n - 1; ++i) lead += std::cos((i - 0.5 * (n - 2)) * b.theta_collision);
  b.accel_max = (b.tension_max * std::cos(beta_min) * lead - b.tension_min * std::cos(b.beta_max)) / m_L;
  if (!(b.accel_max > 0.0))
    throw InvalidInput("team_planner.beta_min", fmt::format("gives a non-positive a_max ({:.3f} m/s^2)", b.accel_max));
  return b;
}

TeamBounds team_bounds(const Scenario& sc, double beta_min) {
  return team_bounds(sc.team.count, sc.load.mass, sc.gravity, sc.cable.length, sc.team.min_separation, beta_min);
}

const char* to_string(LoadStage s) {
  switch (s) {
    case LoadStage::None: return "none";
    case LoadStage::AStarNoPath: return "astar_no_path";
    case LoadStage::SamplingInfeasible: return "sampling_infeasible";
    case LoadStage::LoadQpInfeasible: return "load_qp_infeasible";
  }
  return "unknown";
}

}  // namespace slung::team
