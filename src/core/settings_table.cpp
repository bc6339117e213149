#include "slung/core/settings_table.hpp"
#include "slung/core/types.hpp"

#include <cmath>
#include <fmt/format.h>

// The settings keys are written here and nowhere else under src/: the reader, the writer, the
// checks of the constructors and the docs all go through these tables (key_of() names a member).

namespace slung::settings {

namespace {


// Range shorthands.
constexpr Range positive() { return {0.0, kInf, true, false}; }
constexpr Range non_negative() { return {0.0, kInf, false, false}; }
constexpr Range at_least(double lo) { return {lo, kInf, false, false}; }
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Range left_open(double lo, double hi) { return {lo, hi, true, false}; }
constexpr Range fraction() { return {0.0, 1.0, false, true}; }  // [0, 1)
constexpr Range any() { return {}; }

std::string num(double v) { return fmt::format("{}", v); }

// ---- planner ------------------------------------------------------------------------------------

using P = PlannerSettings;
constexpr Choice kMinkowski[] = {{"trace_min", static_cast<int>(MinkowskiMethod::TraceMin)},
                                 {"directional", static_cast<int>(MinkowskiMethod::Directional)}};

const Field<P> kPlanner[] = {
    {"horizon", &P::horizon, closed(2, 2000), "", "N_T, inputs of the receding plan; complete plans grow it up to `max_duration`"},
    {"dt", &P::dt, left_open(0, 1), "s", "discretization step (RK4)"},
    {"max_outer_iter", &P::max_outer_iter, closed(1, 10000), "", "augmented-Lagrangian updates"},
    {"max_inner_iter", &P::max_inner_iter, closed(1, 10000), "", "iLQR iterations per outer iteration (inexact inner solves)"},
    {"max_total_iter", &P::max_total_iter, closed(1, 1e6), "", "iLQR iterations over all outer iterations"},
    {"time_budget_s", &P::time_budget_s, positive(), "s", "wall-time budget of one receding plan (replanning runs at 10 Hz)"},
    {"constraint_tol", &P::constraint_tol, positive(), "", "accepted violation of c(x) = p^T Q^-1 p - 1 >= 0"},
    {"inner_tol", &P::inner_tol, positive(), "", "relative cost decrease that ends an iLQR solve"},
    {"penalty_init", &P::penalty_init, positive(), "", "initial penalty of the state constraints (collision, floor)"},
    {"input_penalty_init", &P::input_penalty_init, positive(), "", "initial penalty of the input constraints (thrust range, tilt)"},
    {"penalty_scale", &P::penalty_scale, {1.0, kInf, true, false}, "", "penalty growth on insufficient progress"},
    {"penalty_max", &P::penalty_max, positive(), "", "largest penalty; >= `penalty_init`"},
    {"near_active", &P::near_active, closed(0, 1), "", "constraints with 0 <= c < this add their curvature to the iLQR expansion (0: off)"},
    {"margin", &P::margin, closed(0, 5), "m", "extra clearance added to every obstacle semi-axis"},
    {"huber_radius", &P::huber_radius, non_negative(), "m", "beyond this (weighted) distance from the goal the position cost grows linearly (0: quadratic everywhere)"},
    {"min_tension_ratio", &P::min_tension_ratio, fraction(), "", "planned cable tension >= this x m_L g (margin against slack)"},
    {"constraint_substep", &P::constraint_substep, positive(), "s", "state constraints are also checked this often between nodes; <= `dt`"},
    {"stage_culling_from", &P::stage_culling_from, closed(0, 1000000000), "", "with more obstacles than this, each stage evaluates only those whose relevance radius reaches its state (k-d trees; the same plan, docs/maps.md)"},
    {"minkowski", &P::minkowski, any(), "", "over-approximation of the Minkowski sum of two ellipsoids", false, nullptr, kMinkowski},
    {"goal_tolerance", &P::goal_tolerance, positive(), "m", "a complete plan (`slung plan`) ends with the load this close to the goal"},
    {"goal_speed_tolerance", &P::goal_speed_tolerance, positive(), "m/s", "... and load and vehicle slower than this"},
    {"max_duration", &P::max_duration, left_open(0, 3600), "s", "longest complete plan (its horizon grows up to this); >= `horizon` x `dt`"},
    {"q_diag", &P::q_diag, non_negative(), "", "first-order model: state weights of (2.14), Table 4.1; order [x_L q v_L w roll~ pitch~]"},
    {"l_diag", &P::l_diag, non_negative(), "", "first-order model: terminal state weights"},
    {"r_diag", &P::r_diag, positive(), "", "first-order model: input weights [thrust, roll, pitch]"},
    {"time_delay_q_diag", &P::time_delay_q_diag, non_negative(), "", "time-delay model: state weights; order [x_L q v_L w x_Fx x_Fy] (x_F in N)"},
    {"time_delay_l_diag", &P::time_delay_l_diag, non_negative(), "", "time-delay model: terminal state weights"},
    {"time_delay_r_diag", &P::time_delay_r_diag, positive(), "", "time-delay model: input weights [F_x,des, F_y,des, F_z,des] (per N^2)"},
    {"time_delay_jump_weight", &P::time_delay_jump_weight, non_negative(), "1/(N^2 s)", "time-delay model: weight of norm(u_xy - x_F)^2, the Pade output's instantaneous jump (keeps plans off the approximant's inverse response)"},
};

void planner_relations(const P& p) {
  if (!(p.penalty_max >= p.penalty_init))
    throw InvalidInput(key_of(&P::penalty_max),
                       fmt::format("must be >= {} ({}), got {}", key_of(&P::penalty_init), p.penalty_init, p.penalty_max));
  if (p.constraint_substep > p.dt)
    throw InvalidInput(key_of(&P::constraint_substep),
                       fmt::format("must be <= {} ({} s), got {} s", key_of(&P::dt), p.dt, p.constraint_substep));
  if (p.max_duration < p.horizon * p.dt)
    throw InvalidInput(key_of(&P::max_duration),
                       fmt::format("must be >= horizon x dt ({} s), got {}", p.horizon * p.dt, p.max_duration));
}

// ---- controller ---------------------------------------------------------------------------------

using C = ControllerSettings;
const Field<C> kController[] = {
    {"dt", &C::dt, left_open(0, 1), "s", "discretization step of the prediction (the MPC itself runs at `simulation.control_rate`)"},
    {"horizon_min", &C::horizon_min, closed(2, 1000), "", "H_min (steps)"},
    {"horizon_max", &C::horizon_max, closed(2, 1000), "", "H_max (steps); >= `horizon_min`"},
    {"k_adaptive", &C::k_adaptive, non_negative(), "steps/m", "H = round(k x distance to goal), clamped to [H_min, H_max]"},
    {"max_iter", &C::max_iter, closed(1, 1000), "", "SLQ iterations per MPC step (warm started)"},
    {"input_delay", &C::input_delay, closed(0, 1), "s", "actuation delay compensated by forward prediction"},
    {"max_line_search", &C::max_line_search, closed(1, 100), "", "line-search steps"},
    {"k_line", &C::k_line, non_negative(), "", "step i is 10^(-k_line (i-1)/(max_line_search-1))"},
    {"stop_tol", &C::stop_tol, positive(), "", "relative cost decrease that ends the SLQ iterations"},
    {"min_tension_ratio", &C::min_tension_ratio, fraction(), "", "the thrust is raised so that the model's cable tension stays >= this x m_L g (0: off)"},
    {"q_diag", &C::q_diag, non_negative(), "", "first-order model: state weights"},
    {"l_diag", &C::l_diag, non_negative(), "", "first-order model: terminal state weights"},
    {"r_diag", &C::r_diag, positive(), "", "first-order model: input weights [thrust, roll, pitch]"},
    {"time_delay_q_diag", &C::time_delay_q_diag, non_negative(), "", "time-delay model: state weights; order [x_L q v_L w x_Fx x_Fy]"},
    {"time_delay_l_diag", &C::time_delay_l_diag, non_negative(), "", "time-delay model: terminal state weights"},
    {"time_delay_r_diag", &C::time_delay_r_diag, positive(), "", "time-delay model: input weights [F_x,des, F_y,des, F_z,des]"},
    {"time_delay_jump_weight", &C::time_delay_jump_weight, non_negative(), "1/(N^2 s)", "time-delay model: weight of norm(u_xy - x_F)^2 (as `planner.time_delay_jump_weight`; 0: off)"},
};

void controller_relations(const C& c) {
  if (c.horizon_max < c.horizon_min)
    throw InvalidInput(key_of(&C::horizon_max),
                       fmt::format("must be >= {} ({}), got {}", key_of(&C::horizon_min), c.horizon_min, c.horizon_max));
}

// ---- simulation ---------------------------------------------------------------------------------

using M = SimulationSettings;
const Field<M> kSimulation[] = {
    {"duration", &M::duration, positive(), "s", "longest flight"},
    {"truth_rate", &M::truth_rate, at_least(1000), "Hz", "truth-model integration rate"},
    {"attitude_rate", &M::attitude_rate, at_least(250), "Hz", "low-level attitude controller rate; <= `truth_rate`"},
    {"setpoint_delay", &M::setpoint_delay, closed(0, 1), "s", "pure delay on the thrust and attitude setpoints"},
    {"replan_rate", &M::replan_rate, positive(), "Hz", "single: receding-horizon replanning"},
    {"control_rate", &M::control_rate, positive(), "Hz", "MPC / tracking controller rate"},
    {"model_planner_delay", &M::model_planner_delay, any(), "", "a new plan takes effect only after the planner's latency"},
    {"planner_latency", &M::planner_latency, any(), "s", "that latency (fixed, so runs are reproducible); < 0: the measured planner time"},
    {"noise_position", &M::noise_position, non_negative(), "m", "sensor noise, standard deviation"},
    {"noise_velocity", &M::noise_velocity, non_negative(), "m/s", "sensor noise, standard deviation"},
    {"noise_attitude", &M::noise_attitude, non_negative(), "rad", "sensor noise, standard deviation"},
    {"noise_cable_angle", &M::noise_cable_angle, non_negative(), "rad", "cable direction estimate, standard deviation"},
    {"noise_cable_rate", &M::noise_cable_rate, non_negative(), "rad/s", "cable rate estimate, standard deviation"},
    {"wind_mean", &M::wind_mean, any(), "N", "constant wind force on the vehicle"},
    {"wind_gust_std", &M::wind_gust_std, non_negative(), "N", "Ornstein-Uhlenbeck gusts, stationary standard deviation (team: a realistic default when absent)", false, &M::wind_gust_std_given},
    {"wind_gust_tau", &M::wind_gust_tau, positive(), "s", "gust correlation time"},
    {"mass_mismatch", &M::mass_mismatch, left_open(-1, 1), "", "relative error of the true masses (team: a realistic default when absent)", false, &M::mass_mismatch_given},
    {"seed", &M::seed, any(), "", "noise and gust seed (64-bit)"},
    {"goal_tolerance", &M::goal_tolerance, positive(), "m", "load distance to the goal for `reached`"},
    {"goal_speed_tolerance", &M::goal_speed_tolerance, positive(), "m/s", "load speed for `reached`"},
    {"max_slack_duration", &M::max_slack_duration, non_negative(), "s", "single: a slack interval of the elastic truth cable longer than this ends the flight (`slack`)"},
};

void simulation_relations(const M& m) {
  if (m.attitude_rate > m.truth_rate)
    throw InvalidInput(key_of(&M::attitude_rate),
                       fmt::format("must be <= {} ({} Hz), got {} Hz", key_of(&M::truth_rate), m.truth_rate, m.attitude_rate));
}

// ---- team_planner -------------------------------------------------------------------------------

using T = TeamPlannerSettings;
const Field<T> kTeamPlanner[] = {
    {"segments", &T::segments, closed(1, 1000), "", "n_B; `auto`: from the load path's length (docs/team_load.md, \"Time allocation\"; the seed used 15)", true},
    {"segment_duration", &T::segment_duration, left_open(0, 60), "s", "`auto`: 1 s when `segments` is auto too, else the auto duration divided by `segments`; `segments` x this <= 3600 s", true},
    {"samples", &T::samples, closed(1, 1e6), "", "Algorithm 4/5 samples"},
    {"sector_vertices", &T::sector_vertices, closed(3, 64), "", "n_nu, vertices of a safe flight sector"},
    {"grid_resolution", &T::grid_resolution, positive(), "m", "occupancy grid of the path search"},
    {"threads", &T::threads, closed(0, 256), "", "0 = hardware concurrency"},
    {"seed", &T::seed, any(), "", "sampling seed (64-bit)"},
};

// ---- map ----------------------------------------------------------------------------------------

using G = SceneMapSettings;
const Field<G> kMap[] = {
    {"point_cloud", &G::point_cloud, any(), "", "a point cloud, PLY (`.ply`) or PCD (`.pcd`), ascii or binary, relative to the scenario file; every point is a ball of radius `resolution`/2"},
    {"octomap", &G::octomap, any(), "", "an OctoMap (`.bt` binary or `.ot`), relative to the scenario file; its occupied leaves are the obstacles (each voxel enclosed by a ball)"},
    {"resolution", &G::resolution, closed(1e-3, 10), "m", "point clouds only: the points' spacing; each point is dilated by half of it (an OctoMap has its own)", false, &G::resolution_given},
    {"block_size", &G::block_size, closed(0.05, 10), "m", "single planner: the map is binned into cubes of this size; connected occupied cubes become one cylinder (narrow in plan) or a box per column run (docs/maps.md)"},
    {"view_points", &G::view_points, closed(0, 1e6), "", "at most this many map points (decimated) in a result, for the viewer"},
};

void map_relations(const G& g) {
  if (!g.point_cloud.empty() && !g.octomap.empty())
    throw InvalidInput(key_of(&G::octomap), fmt::format("give either {} or {}, not both", key_of(&G::point_cloud), key_of(&G::octomap)));
  if (!g.octomap.empty() && g.resolution_given)
    throw InvalidInput(key_of(&G::resolution), fmt::format("does not apply to {} (an OctoMap has its own resolution)", key_of(&G::octomap)));
}

void team_planner_relations(const T& t) {
  // A flight longer than an hour is sampled at 0.01 s into more memory than a plan needs (found
  // by the property harness: 1e6 s ended in bad_alloc).
  if (t.segments > 0 && t.segment_duration > 0.0 && t.segments * t.segment_duration > 3600.0)
    throw InvalidInput(key_of(&T::segment_duration),
                       fmt::format("{} x segment_duration must be <= 3600 s, got {} x {} = {} s", key_of(&T::segments),
                                   t.segments, t.segment_duration, t.segments * t.segment_duration));
}

// ---- generic ------------------------------------------------------------------------------------

template <class S>
std::string dotted(const Field<S>& f) {
  return std::string(section_of<S>().name) + "." + std::string(f.key);
}

template <class S>
void check_number(const Field<S>& f, double v, int element) {
  if (f.auto_zero && v == 0.0) return;
  if (f.range.contains(v)) return;
  const std::string at = element < 0 ? "" : fmt::format("element {}: ", element);
  const std::string what = f.auto_zero ? fmt::format("must be auto or {}", f.range.describe())
                                       : fmt::format("must be {}", f.range.describe());
  throw InvalidInput(dotted(f), fmt::format("{}{}, got {}", at, what, v));
}

template <class S>
struct CheckVisitor {
  const Field<S>& f;
  const S& s;
  void operator()(double S::* m) const { check_number(f, s.*m, -1); }
  void operator()(int S::* m) const { check_number(f, static_cast<double>(s.*m), -1); }
  void operator()(std::uint64_t S::*) const {}
  void operator()(bool S::*) const {}
  template <std::size_t N>
  void operator()(std::array<double, N> S::* m) const {
    for (std::size_t i = 0; i < N; ++i) check_number(f, (s.*m)[i], static_cast<int>(i));
  }
  void operator()(MinkowskiMethod S::* m) const {
    if (choice_name(f, static_cast<int>(s.*m)).empty())
      throw InvalidInput(dotted(f), fmt::format("unknown value {}", static_cast<int>(s.*m)));
  }
  void operator()(std::string S::*) const {}
};

std::string type_text(bool is_auto, std::string_view what, std::string_view unit) {
  std::string t(what);
  if (!unit.empty()) t += fmt::format(" [{}]", unit);
  if (is_auto) t += " or `auto`";
  return t;
}

template <class S>
struct ValueText {
  const Field<S>& f;
  const S& s;
  std::string operator()(double S::* m) const { return f.auto_zero && s.*m == 0.0 ? "auto" : num(s.*m); }
  std::string operator()(int S::* m) const { return f.auto_zero && s.*m == 0 ? "auto" : fmt::format("{}", s.*m); }
  std::string operator()(std::uint64_t S::* m) const { return fmt::format("{}", s.*m); }
  std::string operator()(bool S::* m) const { return s.*m ? "true" : "false"; }
  template <std::size_t N>
  std::string operator()(std::array<double, N> S::* m) const {
    std::string out;
    for (double x : s.*m) out += (out.empty() ? "" : ", ") + num(x);
    return "[" + out + "]";
  }
  std::string operator()(MinkowskiMethod S::* m) const { return std::string(choice_name(f, static_cast<int>(s.*m))); }
  std::string operator()(std::string S::* m) const { return fmt::format("\"{}\"", s.*m); }
};

template <class S>
struct TypeText {
  const Field<S>& f;
  std::string operator()(double S::*) const { return type_text(f.auto_zero, "number", f.unit); }
  std::string operator()(int S::*) const { return type_text(f.auto_zero, "integer", f.unit); }
  std::string operator()(std::uint64_t S::*) const { return type_text(false, "integer (64-bit)", f.unit); }
  std::string operator()(bool S::*) const { return "bool"; }
  template <std::size_t N>
  std::string operator()(std::array<double, N> S::*) const {
    return type_text(false, fmt::format("{} numbers", N), f.unit);
  }
  std::string operator()(MinkowskiMethod S::*) const { return "string"; }
  std::string operator()(std::string S::*) const { return "string (path)"; }
};

}  // namespace

std::string Range::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return fmt::format("in {}{}, {}{}", lo_open ? '(' : '[', num(lo), num(hi), hi_open ? ')' : ']');
  if (has_lo) return fmt::format("{} {}", lo_open ? ">" : ">=", num(lo));
  if (has_hi) return fmt::format("{} {}", hi_open ? "<" : "<=", num(hi));
  return "";
}

template <>
const Section<PlannerSettings>& section_of<PlannerSettings>() {
  static const Section<PlannerSettings> s{"planner", "slung::PlannerSettings", kPlanner, planner_relations};
  return s;
}
template <>
const Section<ControllerSettings>& section_of<ControllerSettings>() {
  static const Section<ControllerSettings> s{"controller", "slung::ControllerSettings", kController,
                                             controller_relations};
  return s;
}
template <>
const Section<SimulationSettings>& section_of<SimulationSettings>() {
  static const Section<SimulationSettings> s{"simulation", "slung::SimulationSettings", kSimulation,
                                             simulation_relations};
  return s;
}
template <>
const Section<TeamPlannerSettings>& section_of<TeamPlannerSettings>() {
  static const Section<TeamPlannerSettings> s{"team_planner", "slung::TeamPlannerSettings", kTeamPlanner,
                                              team_planner_relations};
  return s;
}

template <>
const Section<SceneMapSettings>& section_of<SceneMapSettings>() {
  static const Section<SceneMapSettings> s{"map", "slung::SceneMapSettings", kMap, map_relations};
  return s;
}

template <class S>
void validate(const S& s) {
  const Section<S>& sec = section_of<S>();
  for (const Field<S>& f : sec.fields) std::visit(CheckVisitor<S>{f, s}, f.member);
  sec.relations(s);
}

template <class S>
std::string value_text(const Field<S>& f, const S& s) {
  return std::visit(ValueText<S>{f, s}, f.member);
}

template <class S>
std::string markdown_table() {
  const Section<S>& sec = section_of<S>();
  const S defaults{};
  std::string out = "| key | type | default | range | meaning |\n|---|---|---|---|---|\n";
  for (const Field<S>& f : sec.fields) {
    std::string range;
    if (!f.choices.empty()) {
      for (const Choice& c : f.choices) range += (range.empty() ? "" : " or ") + fmt::format("`{}`", c.name);
    } else if (std::holds_alternative<std::uint64_t S::*>(f.member)) {
      range = ">= 0";
    } else if (std::holds_alternative<std::string S::*>(f.member)) {
      range = "a readable file";
    } else if (!std::holds_alternative<bool S::*>(f.member)) {
      range = f.range.describe();
      if (range.empty()) range = "any";
      else if (std::holds_alternative<std::array<double, 3> S::*>(f.member) ||
               std::holds_alternative<std::array<double, 14> S::*>(f.member))
        range = "each " + range;  // lists
    }
    out += fmt::format("| `{}` | {} | `{}` | {} | {} |\n", f.key, std::visit(TypeText<S>{f}, f.member), value_text(f, defaults),
                       range, f.doc);
  }
  return out;
}

#define SLUNG_SETTINGS_INSTANTIATE(S)                                  \
  template void validate<S>(const S&);                                 \
  template std::string value_text<S>(const Field<S>&, const S&);       \
  template std::string markdown_table<S>();
SLUNG_SETTINGS_INSTANTIATE(PlannerSettings)
SLUNG_SETTINGS_INSTANTIATE(ControllerSettings)
SLUNG_SETTINGS_INSTANTIATE(SimulationSettings)
SLUNG_SETTINGS_INSTANTIATE(TeamPlannerSettings)
SLUNG_SETTINGS_INSTANTIATE(SceneMapSettings)
#undef SLUNG_SETTINGS_INSTANTIATE

}  // namespace slung::settings
