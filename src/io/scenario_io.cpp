// Strict reader for `slung-scenario/1` (docs/formats.md). Every problem is a slung::InvalidInput
// whose field() is the dotted key path and whose what() reads "<file>: <key>: <reason>".
#include "slung/io/scenario_io.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <type_traits>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/geometry/shapes.hpp"

namespace slung::io {
namespace {

constexpr std::string_view kFormat = "slung-scenario/1";
constexpr double kDeg = std::numbers::pi / 180.0;

using ScenarioError = InvalidFileInput;

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

// Position of the first byte that is not part of a well-formed UTF-8 sequence (no overlong
// forms, no surrogates, at most U+10FFFF), or npos.
std::size_t invalid_utf8_at(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = p[i];
    int len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) len = 1;
    else if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c == 0xE0) len = 3, lo = 0xA0;
    else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) len = 3;
    else if (c == 0xED) len = 3, hi = 0x9F;
    else if (c == 0xF0) len = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) len = 4;
    else if (c == 0xF4) len = 4, hi = 0x8F;
    else return i;
    if (i + static_cast<std::size_t>(len) > n) return i;
    for (int k = 1; k < len; ++k) {
      const unsigned b = p[i + static_cast<std::size_t>(k)];
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += static_cast<std::size_t>(len);
  }
  return std::string::npos;
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "null";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Scalar: return n.Tag() == "!" ? fmt::format("the string \"{}\"", n.Scalar())
                                                      : fmt::format("'{}'", n.Scalar());
    default: return "nothing";
  }
}

/// Shared context: the source name for messages.
struct Ctx {
  std::string source;
  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw ScenarioError(source, field, reason);
  }

  // ---- Scalars. `path` names the key in messages. ---------------------------------------------
  double number(const YAML::Node& n, const std::string& path, std::string_view what = "") const {
    const std::string ctx = what.empty() ? std::string() : std::string(what) + ": ";
    if (!n.IsScalar() || n.Tag() == "!") fail(path, fmt::format("{}expected a number, got {}", ctx, describe(n)));
    const std::string& s = n.Scalar();
    double v = 0.0;
    const char* first = s.data();
    const char* last = s.data() + s.size();
    if (!s.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range && ptr == last) fail(path, fmt::format("{}'{}' is out of range", ctx, s));
    if (s.empty() || ec != std::errc() || ptr != last) {
      const std::string lower = [&] {
        std::string t;
        for (char c : s) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        return t;
      }();
      if (lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos) {
        fail(path, fmt::format("{}must be finite, got '{}'", ctx, s));
      }
      fail(path, fmt::format("{}expected a number, got {}", ctx, describe(n)));
    }
    if (!std::isfinite(v)) fail(path, fmt::format("{}must be finite, got '{}'", ctx, s));
    // Every number of a scenario: 0 or a magnitude in [1e-12, 1e9] (docs/formats.md): values
    // beyond make the numerics overflow or hang, denormals divide into infinities.
    if (std::abs(v) > 1e9 || (v != 0.0 && std::abs(v) < 1e-12))
      fail(path, fmt::format("{}must be 0 or of magnitude in [1e-12, 1e9], got '{}'", ctx, s));
    return v;
  }

  template <class Int>
  Int integer(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar() || n.Tag() == "!") fail(path, fmt::format("expected an integer, got {}", describe(n)));
    const std::string& s = n.Scalar();
    Int v{};
    const char* first = s.data();
    const char* last = s.data() + s.size();
    if (!s.empty() && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range) fail(path, fmt::format("integer '{}' is out of range", s));
    if constexpr (std::is_unsigned_v<Int>) {
      if (!s.empty() && s[0] == '-') fail(path, fmt::format("must be a non-negative integer, got '{}'", s));
    }
    if (s.empty() || ec != std::errc() || ptr != last) {
      fail(path, fmt::format("expected an integer, got {}", describe(n)));
    }
    return v;
  }

  bool boolean(const YAML::Node& n, const std::string& path) const {
    if (n.IsScalar() && n.Tag() != "!") {
      const std::string& s = n.Scalar();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    }
    fail(path, fmt::format("expected true or false, got {}", describe(n)));
  }

  std::string string(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(path, fmt::format("expected a string, got {}", describe(n)));
    const std::string& v = n.Scalar();
    const std::size_t bad = invalid_utf8_at(v);  // results are JSON (UTF-8): refuse it here, not at write time
    if (bad != std::string::npos) fail(path, fmt::format("not valid UTF-8 (byte {} of the string)", bad + 1));
    return v;
  }

  template <std::size_t N>
  std::array<double, N> numbers(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence()) fail(path, fmt::format("expected a list of {} numbers, got {}", N, describe(n)));
    if (n.size() != N) fail(path, fmt::format("expected a list of {} numbers, got {} elements", N, n.size()));
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number(n[i], path, fmt::format("element {}", i));
    return out;
  }

  Vec3 vec3(const YAML::Node& n, const std::string& path) const {
    const auto a = numbers<3>(n, path);
    return Vec3(a[0], a[1], a[2]);
  }
};

/// A YAML mapping at `path`, with strict key checking.
class Section {
 public:
  Section(const Ctx& ctx, const YAML::Node& node, std::string path) : ctx_(ctx), node_(node), path_(std::move(path)) {
    if (!node_.IsMap()) ctx_.fail(path_, fmt::format("expected a mapping, got {}", describe(node_)));
  }

  /// Rejects keys not in `allowed` (naming the dotted key) and duplicate keys.
  void allow(std::initializer_list<std::string_view> allowed) const {
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) ctx_.fail(path_, fmt::format("keys must be strings, got {}", describe(kv.first)));
      const std::string key = kv.first.Scalar();
      bool ok = false;
      for (std::string_view a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string list;
        for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        ctx_.fail(join(path_, key), fmt::format("unknown key (allowed here: {})", list));
      }
      if (!seen.insert(key).second) ctx_.fail(join(path_, key), "duplicate key");
    }
  }

  bool has(std::string_view key) const { return static_cast<bool>(node_[std::string(key)]); }
  YAML::Node get(std::string_view key) const { return node_[std::string(key)]; }
  YAML::Node require(std::string_view key) const {
    YAML::Node n = node_[std::string(key)];
    if (!n) ctx_.fail(key_path(key), "required key is missing");
    return n;
  }
  std::string key_path(std::string_view key) const { return join(path_, key); }
  const std::string& path() const { return path_; }
  const Ctx& ctx() const { return ctx_; }

  // Optional readers: leave `out` unchanged when the key is absent.
  void read(std::string_view key, double& out) const {
    if (has(key)) out = ctx_.number(get(key), key_path(key));
  }
  void read(std::string_view key, int& out) const {
    if (has(key)) out = ctx_.integer<int>(get(key), key_path(key));
  }
  void read(std::string_view key, std::uint64_t& out) const {
    if (has(key)) out = ctx_.integer<std::uint64_t>(get(key), key_path(key));
  }
  void read(std::string_view key, bool& out) const {
    if (has(key)) out = ctx_.boolean(get(key), key_path(key));
  }
  void read(std::string_view key, std::string& out) const {
    if (has(key)) out = ctx_.string(get(key), key_path(key));
  }
  template <std::size_t N>
  void read(std::string_view key, std::array<double, N>& out) const {
    if (has(key)) out = ctx_.numbers<N>(get(key), key_path(key));
  }
  void read(std::string_view key, Vec3& out) const {
    if (has(key)) out = ctx_.vec3(get(key), key_path(key));
  }
  double required_number(std::string_view key) const { return ctx_.number(require(key), key_path(key)); }
  Vec3 required_vec3(std::string_view key) const { return ctx_.vec3(require(key), key_path(key)); }

  // Range checks (also applied to defaults, so cross-field checks see the final values).
  void positive(std::string_view key, double v) const {
    if (!(v > 0.0)) ctx_.fail(key_path(key), fmt::format("must be > 0, got {}", v));
  }
  void non_negative(std::string_view key, double v) const {
    if (!(v >= 0.0)) ctx_.fail(key_path(key), fmt::format("must be >= 0, got {}", v));
  }
  void at_least(std::string_view key, double v, double lo) const {
    if (!(v >= lo)) ctx_.fail(key_path(key), fmt::format("must be >= {}, got {}", lo, v));
  }
  /// A fraction of a reference value (the minimum-tension ratios): in [0, 1).
  void fraction(std::string_view key, double v, std::string_view reference) const {
    if (!(v >= 0.0 && v < 1.0)) ctx_.fail(key_path(key), fmt::format("must be in [0, 1) ({} is 1), got {}", reference, v));
  }
  void at_most(std::string_view key, double v, double hi) const {
    if (!(v <= hi)) ctx_.fail(key_path(key), fmt::format("must be <= {}, got {}", hi, v));
  }
  template <std::size_t N>
  void non_negative(std::string_view key, const std::array<double, N>& a) const {
    for (std::size_t i = 0; i < N; ++i)
      if (!(a[i] >= 0.0)) ctx_.fail(key_path(key), fmt::format("element {}: must be >= 0, got {}", i, a[i]));
  }
  template <std::size_t N>
  void positive(std::string_view key, const std::array<double, N>& a) const {
    for (std::size_t i = 0; i < N; ++i)
      if (!(a[i] > 0.0)) ctx_.fail(key_path(key), fmt::format("element {}: must be > 0, got {}", i, a[i]));
  }
  void positive(std::string_view key, const Vec3& a) const {
    for (int i = 0; i < 3; ++i)
      if (!(a[i] > 0.0)) ctx_.fail(key_path(key), fmt::format("element {}: must be > 0, got {}", i, a[i]));
  }

 private:
  const Ctx& ctx_;
  YAML::Node node_;
  std::string path_;
};

// ---- Settings sections ---------------------------------------------------------------------------

MinkowskiMethod parse_minkowski(const Section& s, const YAML::Node& n) {
  const std::string v = s.ctx().string(n, s.key_path("minkowski"));
  if (v == "trace_min") return MinkowskiMethod::TraceMin;
  if (v == "directional") return MinkowskiMethod::Directional;
  s.ctx().fail(s.key_path("minkowski"), fmt::format("unknown method '{}' (expected trace_min or directional)", v));
}

void parse_planner(const Ctx& ctx, const YAML::Node& node, PlannerSettings& p) {
  const Section s(ctx, node, "planner");
  s.allow({"horizon", "dt", "max_outer_iter", "max_inner_iter", "max_total_iter", "time_budget_s", "constraint_tol",
           "inner_tol", "penalty_init", "input_penalty_init", "penalty_scale", "penalty_max", "near_active", "margin", "min_tension_ratio", "huber_radius", "constraint_substep",
           "minkowski", "goal_tolerance", "goal_speed_tolerance", "max_duration", "q_diag", "l_diag", "r_diag"});
  s.read("horizon", p.horizon);
  s.read("dt", p.dt);
  s.read("max_outer_iter", p.max_outer_iter);
  s.read("max_inner_iter", p.max_inner_iter);
  s.read("max_total_iter", p.max_total_iter);
  s.read("time_budget_s", p.time_budget_s);
  s.read("constraint_tol", p.constraint_tol);
  s.read("inner_tol", p.inner_tol);
  s.read("penalty_init", p.penalty_init);
  s.read("input_penalty_init", p.input_penalty_init);
  s.read("penalty_scale", p.penalty_scale);
  s.read("penalty_max", p.penalty_max);
  s.read("near_active", p.near_active);
  s.read("margin", p.margin);
  s.read("min_tension_ratio", p.min_tension_ratio);
  s.read("huber_radius", p.huber_radius);
  s.read("constraint_substep", p.constraint_substep);
  if (s.has("minkowski")) p.minkowski = parse_minkowski(s, s.get("minkowski"));
  s.read("goal_tolerance", p.goal_tolerance);
  s.read("goal_speed_tolerance", p.goal_speed_tolerance);
  s.read("max_duration", p.max_duration);
  s.read("q_diag", p.q_diag);
  s.read("l_diag", p.l_diag);
  s.read("r_diag", p.r_diag);

  s.at_least("horizon", p.horizon, 2);
  s.at_most("horizon", p.horizon, 2000);
  s.positive("dt", p.dt);
  s.at_most("dt", p.dt, 1.0);
  s.at_most("max_outer_iter", p.max_outer_iter, 10000);
  s.at_most("max_inner_iter", p.max_inner_iter, 10000);
  s.at_most("max_total_iter", p.max_total_iter, 1000000);
  s.at_most("near_active", p.near_active, 1.0);
  s.at_most("margin", p.margin, 5.0);
  s.at_least("max_outer_iter", p.max_outer_iter, 1);
  s.at_least("max_inner_iter", p.max_inner_iter, 1);
  s.at_least("max_total_iter", p.max_total_iter, 1);
  s.positive("time_budget_s", p.time_budget_s);
  s.positive("constraint_tol", p.constraint_tol);
  s.positive("inner_tol", p.inner_tol);
  s.positive("penalty_init", p.penalty_init);
  s.positive("input_penalty_init", p.input_penalty_init);
  if (!(p.penalty_scale > 1.0)) ctx.fail(s.key_path("penalty_scale"), fmt::format("must be > 1, got {}", p.penalty_scale));
  if (!(p.penalty_max >= p.penalty_init)) {
    ctx.fail(s.key_path("penalty_max"), fmt::format("must be >= penalty_init ({}), got {}", p.penalty_init, p.penalty_max));
  }
  s.non_negative("near_active", p.near_active);
  s.non_negative("margin", p.margin);
  s.fraction("min_tension_ratio", p.min_tension_ratio, "the hover tension m_L g");
  s.non_negative("huber_radius", p.huber_radius);
  s.positive("constraint_substep", p.constraint_substep);
  if (p.constraint_substep > p.dt) {
    ctx.fail(s.key_path("constraint_substep"),
             fmt::format("must be <= planner.dt ({} s), got {} s", p.dt, p.constraint_substep));
  }
  s.positive("goal_tolerance", p.goal_tolerance);
  s.positive("goal_speed_tolerance", p.goal_speed_tolerance);
  s.positive("max_duration", p.max_duration);
  if (p.max_duration > 3600.0)
    ctx.fail(s.key_path("max_duration"), fmt::format("must be <= 3600 s, got {}", p.max_duration));
  if (p.max_duration < p.horizon * p.dt)
    ctx.fail(s.key_path("max_duration"),
             fmt::format("must be >= horizon x dt ({} s), got {}", p.horizon * p.dt, p.max_duration));
  s.non_negative("q_diag", p.q_diag);
  s.non_negative("l_diag", p.l_diag);
  s.positive("r_diag", p.r_diag);
}

void parse_controller(const Ctx& ctx, const YAML::Node& node, ControllerSettings& c) {
  const Section s(ctx, node, "controller");
  s.allow({"dt", "horizon_min", "horizon_max", "k_adaptive", "max_iter", "input_delay", "max_line_search", "k_line",
           "stop_tol", "min_tension_ratio", "q_diag", "l_diag", "r_diag"});
  s.read("dt", c.dt);
  s.read("horizon_min", c.horizon_min);
  s.read("horizon_max", c.horizon_max);
  s.read("k_adaptive", c.k_adaptive);
  s.read("max_iter", c.max_iter);
  s.read("input_delay", c.input_delay);
  s.read("max_line_search", c.max_line_search);
  s.read("k_line", c.k_line);
  s.read("stop_tol", c.stop_tol);
  s.read("min_tension_ratio", c.min_tension_ratio);
  s.read("q_diag", c.q_diag);
  s.read("l_diag", c.l_diag);
  s.read("r_diag", c.r_diag);

  s.positive("dt", c.dt);
  s.at_most("dt", c.dt, 1.0);
  s.at_least("horizon_min", c.horizon_min, 2);
  s.at_most("horizon_max", c.horizon_max, 1000);
  s.at_most("max_iter", c.max_iter, 1000);
  s.at_most("max_line_search", c.max_line_search, 100);
  s.at_most("input_delay", c.input_delay, 1.0);
  if (c.horizon_max < c.horizon_min) {
    ctx.fail(s.key_path("horizon_max"), fmt::format("must be >= horizon_min ({}), got {}", c.horizon_min, c.horizon_max));
  }
  s.non_negative("k_adaptive", c.k_adaptive);
  s.at_least("max_iter", c.max_iter, 1);
  s.non_negative("input_delay", c.input_delay);
  s.at_least("max_line_search", c.max_line_search, 1);
  s.non_negative("k_line", c.k_line);
  s.positive("stop_tol", c.stop_tol);
  s.fraction("min_tension_ratio", c.min_tension_ratio, "the hover tension m_L g");
  s.non_negative("q_diag", c.q_diag);
  s.non_negative("l_diag", c.l_diag);
  s.positive("r_diag", c.r_diag);
}

void parse_simulation(const Ctx& ctx, const YAML::Node& node, SimulationSettings& m) {
  const Section s(ctx, node, "simulation");
  s.allow({"duration", "truth_rate", "attitude_rate", "setpoint_delay", "replan_rate", "control_rate",
           "model_planner_delay", "planner_latency", "noise_position", "noise_velocity", "noise_attitude",
           "noise_cable_angle", "noise_cable_rate", "wind_mean", "wind_gust_std", "wind_gust_tau", "mass_mismatch",
           "seed", "goal_tolerance", "goal_speed_tolerance", "max_slack_duration"});
  s.read("duration", m.duration);
  s.read("truth_rate", m.truth_rate);
  s.read("attitude_rate", m.attitude_rate);
  s.read("setpoint_delay", m.setpoint_delay);
  s.read("replan_rate", m.replan_rate);
  s.read("control_rate", m.control_rate);
  s.read("model_planner_delay", m.model_planner_delay);
  s.read("planner_latency", m.planner_latency);  // < 0: use the measured planner time
  s.read("noise_position", m.noise_position);
  s.read("noise_velocity", m.noise_velocity);
  s.read("noise_attitude", m.noise_attitude);
  s.read("noise_cable_angle", m.noise_cable_angle);
  s.read("noise_cable_rate", m.noise_cable_rate);
  s.read("wind_mean", m.wind_mean);
  s.read("wind_gust_std", m.wind_gust_std);
  s.read("wind_gust_tau", m.wind_gust_tau);
  s.read("mass_mismatch", m.mass_mismatch);
  if (s.has("wind_gust_std")) m.wind_gust_std_given = true;
  if (s.has("mass_mismatch")) m.mass_mismatch_given = true;
  s.read("seed", m.seed);
  s.read("goal_tolerance", m.goal_tolerance);
  s.read("goal_speed_tolerance", m.goal_speed_tolerance);
  s.read("max_slack_duration", m.max_slack_duration);

  s.positive("duration", m.duration);
  s.positive("truth_rate", m.truth_rate);
  s.at_least("attitude_rate", m.attitude_rate, 250.0);
  if (m.attitude_rate > m.truth_rate) {
    ctx.fail(s.key_path("attitude_rate"),
             fmt::format("must be <= truth_rate ({} Hz), got {} Hz", m.truth_rate, m.attitude_rate));
  }
  s.non_negative("setpoint_delay", m.setpoint_delay);
  s.positive("replan_rate", m.replan_rate);
  s.positive("control_rate", m.control_rate);
  s.non_negative("noise_position", m.noise_position);
  s.non_negative("noise_velocity", m.noise_velocity);
  s.non_negative("noise_attitude", m.noise_attitude);
  s.non_negative("noise_cable_angle", m.noise_cable_angle);
  s.non_negative("noise_cable_rate", m.noise_cable_rate);
  s.non_negative("wind_gust_std", m.wind_gust_std);
  s.positive("wind_gust_tau", m.wind_gust_tau);
  if (!(m.mass_mismatch > -1.0) || m.mass_mismatch > 1.0) {
    ctx.fail(s.key_path("mass_mismatch"),
             fmt::format("must be in (-1, 1] (true masses positive, at most twice the planned ones), got {}",
                         m.mass_mismatch));
  }
  s.positive("goal_tolerance", m.goal_tolerance);
  s.positive("goal_speed_tolerance", m.goal_speed_tolerance);
  s.non_negative("max_slack_duration", m.max_slack_duration);
}

void parse_team_planner(const Ctx& ctx, const YAML::Node& node, TeamPlannerSettings& t) {
  const Section s(ctx, node, "team_planner");
  s.allow({"segments", "segment_duration", "samples", "sector_vertices", "grid_resolution", "threads", "seed"});
  // `auto` (stored as 0): chosen from the load path's length (docs/team_load.md, "Time allocation").
  auto is_auto = [&](const char* key) {
    const YAML::Node v = s.get(key);
    return v && v.IsScalar() && v.Scalar() == "auto";
  };
  if (is_auto("segments")) {
    t.segments = 0;
  } else if (s.has("segments")) {
    s.read("segments", t.segments);
    s.at_least("segments", t.segments, 1);
  }
  if (is_auto("segment_duration")) {
    t.segment_duration = 0.0;
  } else if (s.has("segment_duration")) {
    s.read("segment_duration", t.segment_duration);
    s.positive("segment_duration", t.segment_duration);
  }
  s.read("samples", t.samples);
  s.read("sector_vertices", t.sector_vertices);
  s.read("grid_resolution", t.grid_resolution);
  s.read("threads", t.threads);
  s.read("seed", t.seed);

  s.at_least("samples", t.samples, 1);
  s.at_most("samples", t.samples, 1000000);
  s.at_least("sector_vertices", t.sector_vertices, 3);
  s.at_most("sector_vertices", t.sector_vertices, 64);
  s.at_most("threads", t.threads, 256);
  if (t.segments > 1000) ctx.fail(s.key_path("segments"), fmt::format("must be <= 1000, got {}", t.segments));
  // A Bernstein piece longer than a minute is no plan this method makes (the automatic time
  // allocation gives about 1 s), and a flight longer than an hour is sampled at 0.01 s into more
  // memory than a plan needs (found by the property harness: 1e6 s ended in bad_alloc).
  if (t.segment_duration > 60.0)
    ctx.fail(s.key_path("segment_duration"), fmt::format("must be <= 60, got {}", t.segment_duration));
  if (t.segments > 0 && t.segment_duration > 0.0 && t.segments * t.segment_duration > 3600.0)
    ctx.fail(s.key_path("segment_duration"),
             fmt::format("segments x segment_duration must be <= 3600 s, got {} x {} = {} s", t.segments,
                         t.segment_duration, t.segments * t.segment_duration));
  s.positive("grid_resolution", t.grid_resolution);
  s.non_negative("threads", t.threads);
}

// ---- Physical sections ---------------------------------------------------------------------------

void parse_vehicle(const Ctx& ctx, const YAML::Node& node, SystemKind system, VehicleParams& v, bool& has_thrust) {
  const Section s(ctx, node, "vehicle");
  s.allow({"mass", "radius", "height", "attitude_response", "thrust_range", "max_tilt_deg", "inertia"});
  v.mass = s.required_number("mass");
  v.radius = s.required_number("radius");
  v.height = s.required_number("height");
  s.positive("mass", v.mass);
  s.positive("radius", v.radius);
  s.positive("height", v.height);
  if (system == SystemKind::Single && !s.has("attitude_response")) {
    ctx.fail(s.key_path("attitude_response"), "required key is missing (system: single)");
  }
  if (s.has("attitude_response")) {
    const Section a(ctx, s.get("attitude_response"), s.key_path("attitude_response"));
    a.allow({"a", "b"});
    v.attitude_a = a.required_number("a");
    v.attitude_b = a.required_number("b");
    if (!(v.attitude_a < 0.0)) {
      ctx.fail(a.key_path("a"), fmt::format("must be < 0 (a stable attitude response), got {}", v.attitude_a));
    }
    a.positive("b", v.attitude_b);
  }
  has_thrust = s.has("thrust_range");
  if (has_thrust) {
    const auto tr = ctx.numbers<2>(s.get("thrust_range"), s.key_path("thrust_range"));
    if (tr[0] < 0.0) ctx.fail(s.key_path("thrust_range"), fmt::format("minimum must be >= 0, got {}", tr[0]));
    if (!(tr[0] < tr[1])) {
      ctx.fail(s.key_path("thrust_range"), fmt::format("minimum must be < maximum, got [{}, {}]", tr[0], tr[1]));
    }
    v.thrust_min = tr[0];
    v.thrust_max = tr[1];
  }
  if (s.has("max_tilt_deg")) {
    const double deg = ctx.number(s.get("max_tilt_deg"), s.key_path("max_tilt_deg"));
    if (!(deg > 0.0 && deg < 90.0)) {
      ctx.fail(s.key_path("max_tilt_deg"), fmt::format("must be in (0, 90) degrees, got {}", deg));
    }
    v.max_tilt = deg * kDeg;
  }
  s.read("inertia", v.inertia);
  s.positive("inertia", v.inertia);
}

Obstacle parse_obstacle(const Ctx& ctx, const YAML::Node& node, const std::string& path) {
  const Section s(ctx, node, path);
  Obstacle ob;
  const std::string shape = ctx.string(s.require("shape"), s.key_path("shape"));
  if (shape == "ellipsoid") {
    s.allow({"shape", "name", "center", "semi_axes", "yaw_deg"});
    ob.shape = Obstacle::Shape::Ellipsoid;
    ob.center = s.required_vec3("center");
    ob.semi_axes = s.required_vec3("semi_axes");
    s.positive("semi_axes", ob.semi_axes);
    double yaw_deg = 0.0;
    s.read("yaw_deg", yaw_deg);
    ob.yaw = yaw_deg * kDeg;
  } else if (shape == "box") {
    s.allow({"shape", "name", "min", "max"});
    ob.shape = Obstacle::Shape::Box;
    ob.min = s.required_vec3("min");
    ob.max = s.required_vec3("max");
    for (int i = 0; i < 3; ++i) {
      if (!(ob.min[i] < ob.max[i])) {
        ctx.fail(s.key_path("max"), fmt::format("must exceed min on every axis; axis {}: min {} >= max {}", "xyz"[i],
                                                ob.min[i], ob.max[i]));
      }
    }
    ob.center = 0.5 * (ob.min + ob.max);
  } else if (shape == "cylinder") {
    s.allow({"shape", "name", "center", "radius", "z_range"});
    ob.shape = Obstacle::Shape::Cylinder;
    const auto c = ctx.numbers<2>(s.require("center"), s.key_path("center"));
    ob.center = Vec3(c[0], c[1], 0.0);
    ob.radius = s.required_number("radius");
    s.positive("radius", ob.radius);
    if (s.has("z_range")) {
      const auto z = ctx.numbers<2>(s.get("z_range"), s.key_path("z_range"));
      if (!(z[0] < z[1])) ctx.fail(s.key_path("z_range"), fmt::format("lower must be < upper, got [{}, {}]", z[0], z[1]));
      ob.z_min = z[0];
      ob.z_max = z[1];
    }
  } else {
    ctx.fail(s.key_path("shape"), fmt::format("unknown shape '{}' (expected ellipsoid, box or cylinder)", shape));
  }
  s.read("name", ob.name);
  return ob;
}

std::string obstacle_label(const Scenario& sc, std::size_t i) {
  const std::string& name = sc.obstacles[i].name;
  return name.empty() ? fmt::format("obstacles[{}]", i) : fmt::format("obstacles[{}] '{}'", i, name);
}

/// Start/goal: above the floor, inside the world bounds, clear of every obstacle.
void check_endpoint(const Ctx& ctx, const Scenario& sc, const Vec3& load, const std::string& field) {
  const double rL = sc.load.radius;
  const double floor = sc.world.floor_z();
  if (load.z() - rL < floor) {
    ctx.fail(field, fmt::format("load (radius {} m) at z = {} is below the floor z = {}{}", rL, load.z(), floor,
                                sc.world.has_bounds ? " (world.bounds)" : ""));
  }
  const bool single = sc.system == SystemKind::Single;
  const Vec3 vehicle = load + Vec3(0.0, 0.0, sc.cable.length);
  if (sc.world.has_bounds) {
    auto outside = [&](const Vec3& p) {
      return (p.array() < sc.world.lower.array()).any() || (p.array() > sc.world.upper.array()).any();
    };
    if (outside(load)) ctx.fail(field, fmt::format("load [{}, {}, {}] is outside world.bounds", load.x(), load.y(), load.z()));
    if (single && outside(vehicle)) {
      ctx.fail(field, fmt::format("vehicle above the load (z = {}) is outside world.bounds", vehicle.z()));
    }
  }
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    const Obstacle& ob = sc.obstacles[i];
    const double dL = geometry::signed_distance(ob, load);
    if (dL < rL) {
      ctx.fail(field, fmt::format("load (radius {} m) intersects {}: distance {:.4g} m", rL, obstacle_label(sc, i), dL));
    }
    if (!single) continue;
    const double dM = geometry::signed_distance(ob, vehicle);
    if (dM < sc.vehicle.radius) {
      ctx.fail(field, fmt::format("vehicle (radius {} m, {} m above the load) intersects {}: distance {:.4g} m",
                                  sc.vehicle.radius, sc.cable.length, obstacle_label(sc, i), dM));
    }
    const double dC = geometry::segment_signed_distance(ob, load, vehicle, 0.01);
    if (dC < sc.cable.radius) {
      ctx.fail(field, fmt::format("vertical cable (radius {} m) intersects {}: distance {:.4g} m", sc.cable.radius,
                                  obstacle_label(sc, i), dC));
    }
  }
}

Scenario parse_root(const Ctx& ctx, const YAML::Node& root) {
  if (!root || root.IsNull()) ctx.fail("", "empty document (expected a mapping starting with 'format: slung-scenario/1')");
  const Section s(ctx, root, "");

  // Format first: a file of another kind should be reported as such, not by its first odd key.
  const std::string format = ctx.string(s.require("format"), "format");
  if (format != kFormat) {
    ctx.fail("format", fmt::format("unsupported format '{}' (this reader accepts '{}')", format, kFormat));
  }
  s.allow({"format", "name", "system", "gravity", "vehicle", "load", "cable", "start", "goal", "obstacles", "world",
           "vehicles", "planner", "controller", "simulation", "team_planner"});

  Scenario sc;
  sc.source = ctx.source;
  s.read("name", sc.name);
  const std::string system = ctx.string(s.require("system"), "system");
  if (system == "single") {
    sc.system = SystemKind::Single;
  } else if (system == "team") {
    sc.system = SystemKind::Team;
  } else {
    ctx.fail("system", fmt::format("unknown system '{}' (expected single or team)", system));
  }
  const bool team = sc.system == SystemKind::Team;
  s.read("gravity", sc.gravity);
  s.at_least("gravity", sc.gravity, 0.1);
  s.at_most("gravity", sc.gravity, 100.0);

  bool has_thrust = false;
  parse_vehicle(ctx, s.require("vehicle"), sc.system, sc.vehicle, has_thrust);
  {
    const Section l(ctx, s.require("load"), "load");
    l.allow({"mass", "radius"});
    sc.load.mass = l.required_number("mass");
    sc.load.radius = l.required_number("radius");
    l.positive("mass", sc.load.mass);
    l.positive("radius", sc.load.radius);
  }
  {
    const Section c(ctx, s.require("cable"), "cable");
    c.allow({"length", "radius"});
    sc.cable.length = c.required_number("length");
    sc.cable.radius = c.required_number("radius");
    c.positive("length", sc.cable.length);
    c.at_least("length", sc.cable.length, 0.05);
    c.at_most("length", sc.cable.length, 100.0);
    c.positive("radius", sc.cable.radius);
  }
  if (s.has("vehicles")) {
    if (!team) ctx.fail("vehicles", "only allowed with system: team");
    const Section v(ctx, s.get("vehicles"), "vehicles");
    v.allow({"count", "min_separation"});
    v.read("count", sc.team.count);
    v.read("min_separation", sc.team.min_separation);
    v.at_least("count", sc.team.count, 2);
    v.at_most("count", sc.team.count, 16);
    v.positive("min_separation", sc.team.min_separation);
  }
  {
    const double m = team ? sc.vehicle.mass + sc.load.mass / sc.team.count : sc.vehicle.mass + sc.load.mass;
    if (!has_thrust) {
      sc.vehicle.thrust_min = 0.0;
      sc.vehicle.thrust_max = 2.0 * m * sc.gravity;
    } else if (!(sc.vehicle.thrust_max > m * sc.gravity)) {  // an impossible limit: it cannot even hover
      ctx.fail("vehicle.thrust_range",
               fmt::format("the maximum {} N cannot hold the vehicle and its share of the load at hover ({:.4g} N from "
                           "vehicle.mass, load.mass{} and gravity)",
                           sc.vehicle.thrust_max, m * sc.gravity, team ? ", vehicles.count" : ""));
    }
  }

  if (s.has("world")) {
    const Section w(ctx, s.get("world"), "world");
    w.allow({"bounds"});
    const YAML::Node b = w.require("bounds");
    const std::string path = w.key_path("bounds");
    if (!b.IsSequence() || b.size() != 2) {
      ctx.fail(path, fmt::format("expected [[xmin, ymin, zmin], [xmax, ymax, zmax]], got {}",
                                 b.IsSequence() ? fmt::format("{} elements", b.size()) : describe(b)));
    }
    sc.world.lower = ctx.vec3(b[0], path);
    sc.world.upper = ctx.vec3(b[1], path);
    for (int i = 0; i < 3; ++i) {
      if (!(sc.world.lower[i] < sc.world.upper[i])) {
        ctx.fail(path, fmt::format("lower corner must be below the upper corner; axis {}: {} >= {}", "xyz"[i],
                                   sc.world.lower[i], sc.world.upper[i]));
      }
    }
    sc.world.has_bounds = true;
  } else if (team) {
    ctx.fail("world", "required section is missing (system: team needs world.bounds)");
  }

  if (s.has("obstacles")) {
    const YAML::Node obs = s.get("obstacles");
    if (!obs.IsNull()) {
      if (!obs.IsSequence()) ctx.fail("obstacles", fmt::format("expected a list, got {}", describe(obs)));
      for (std::size_t i = 0; i < obs.size(); ++i) {
        sc.obstacles.push_back(parse_obstacle(ctx, obs[i], fmt::format("obstacles[{}]", i)));
      }
    }
  }

  if (s.has("planner")) parse_planner(ctx, s.get("planner"), sc.planner);
  if (s.has("controller")) parse_controller(ctx, s.get("controller"), sc.controller);
  if (s.has("simulation")) parse_simulation(ctx, s.get("simulation"), sc.simulation);
  if (s.has("team_planner")) parse_team_planner(ctx, s.get("team_planner"), sc.team_planner);

  for (const char* which : {"start", "goal"}) {
    const Section e(ctx, s.require(which), which);
    e.allow({"load_position"});
    const Vec3 p = e.required_vec3("load_position");
    (std::string_view(which) == "start" ? sc.start_load : sc.goal_load) = p;
  }
  check_endpoint(ctx, sc, sc.start_load, "start.load_position");
  check_endpoint(ctx, sc, sc.goal_load, "goal.load_position");
  return sc;
}

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
template <std::size_t N>
nlohmann::json arr_json(const std::array<double, N>& a) {
  nlohmann::json j = nlohmann::json::array();
  for (double x : a) j.push_back(x);
  return j;
}

/// The first YAML document of `text` and the line (1-based) where a second, non-empty one
/// starts (0: none). Found from the document markers, which YAML only allows at the start of a
/// line ("---" or "..." followed by a blank or the end of the line): yaml-cpp 0.7's LoadAll loops
/// forever on some broken streams (a lone ",": jbeder/yaml-cpp#1040, fixed upstream by #1319),
/// so only the first document is handed to the parser.
struct FirstDocument {
  std::string_view text;
  int second_line = 0;
};

FirstDocument first_document(std::string_view text) {
  auto marker = [](std::string_view line, std::string_view m) {
    return line.substr(0, 3) == m && (line.size() == 3 || line[3] == ' ' || line[3] == '\t' || line[3] == '\r');
  };
  auto has_content = [](std::string_view rest) {
    const std::size_t i = rest.find_first_not_of(" \t\r");
    return i != std::string_view::npos && rest[i] != '#';
  };
  FirstDocument out{text, 0};
  int doc = 0, line_no = 0;
  bool opened = false, content = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = text.substr(pos, eol - pos);
    ++line_no;
    if (marker(line, "---")) {
      if (opened || content) {  // the next document starts here
        if (doc == 0) out.text = text.substr(0, pos);
        ++doc;
        content = false;
      }
      opened = true;
      content = has_content(line.substr(3));
    } else if (marker(line, "...")) {
      if (doc == 0) out.text = text.substr(0, pos);
      ++doc;
      opened = content = false;
    } else if (!(line.size() > 0 && line[0] == '%' && !opened && !content)) {  // not a directive
      content = content || has_content(line);
    }
    if (doc > 0 && content) {
      out.second_line = line_no;
      return out;
    }
    pos = eol + 1;
  }
  return out;
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& source) {
  const Ctx ctx{source};
  YAML::Node root;
  try {
    // A second document (even a broken or empty-looking one with content) is an error.
    const FirstDocument first = first_document(yaml_text);
    if (first.second_line > 0)
      ctx.fail("", fmt::format("the file holds more than one YAML document (the second at line {}); a scenario is "
                               "a single document",
                               first.second_line));
    root = YAML::Load(std::string(first.text));
  } catch (const YAML::Exception& e) {
    ctx.fail("", fmt::format("YAML syntax error at line {}, column {}: {}", e.mark.line + 1, e.mark.column + 1, e.msg));
  }
  try {
    return parse_root(ctx, root);
  } catch (const InvalidInput&) {
    throw;
  } catch (const YAML::Exception& e) {  // should not happen: every access is checked first
    ctx.fail("", fmt::format("YAML error at line {}, column {}: {}", e.mark.line + 1, e.mark.column + 1, e.msg));
  }
}

Scenario load_scenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InvalidInput("", fmt::format("{}: is a directory, not a scenario file", path));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput("", fmt::format("{}: cannot open scenario file (missing or unreadable)", path));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InvalidInput("", fmt::format("{}: error while reading the scenario file", path));
  return parse_scenario(text.str(), path);
}

nlohmann::json scenario_to_json(const Scenario& sc) {
  using nlohmann::json;
  const bool team = sc.system == SystemKind::Team;
  json j;
  j["format"] = kFormat;
  j["name"] = sc.name;
  j["system"] = team ? "team" : "single";
  j["gravity"] = sc.gravity;
  const VehicleParams& v = sc.vehicle;
  j["vehicle"] = {{"mass", v.mass},
                  {"radius", v.radius},
                  {"height", v.height},
                  {"attitude_response", {{"a", v.attitude_a}, {"b", v.attitude_b}}},
                  {"thrust_range", json::array({v.thrust_min, v.thrust_max})},
                  {"max_tilt_deg", v.max_tilt / kDeg},
                  {"inertia", vec_json(v.inertia)}};
  j["load"] = {{"mass", sc.load.mass}, {"radius", sc.load.radius}};
  j["cable"] = {{"length", sc.cable.length}, {"radius", sc.cable.radius}};
  j["start"] = {{"load_position", vec_json(sc.start_load)}};
  j["goal"] = {{"load_position", vec_json(sc.goal_load)}};
  json obs = json::array();
  for (const Obstacle& ob : sc.obstacles) {
    json o;
    o["name"] = ob.name;
    switch (ob.shape) {
      case Obstacle::Shape::Ellipsoid:
        o["shape"] = "ellipsoid";
        o["center"] = vec_json(ob.center);
        o["semi_axes"] = vec_json(ob.semi_axes);
        o["yaw_deg"] = ob.yaw / kDeg;
        break;
      case Obstacle::Shape::Box:
        o["shape"] = "box";
        o["min"] = vec_json(ob.min);
        o["max"] = vec_json(ob.max);
        break;
      case Obstacle::Shape::Cylinder:
        o["shape"] = "cylinder";
        o["center"] = json::array({ob.center.x(), ob.center.y()});
        o["radius"] = ob.radius;
        // Unbounded (the Obstacle defaults or infinite): omitted, as in the YAML.
        if (std::isfinite(ob.z_min) && std::isfinite(ob.z_max) && ob.z_min > -1e8 && ob.z_max < 1e8) {
          o["z_range"] = json::array({ob.z_min, ob.z_max});
        }
        break;
    }
    obs.push_back(std::move(o));
  }
  j["obstacles"] = std::move(obs);
  if (sc.world.has_bounds) j["world"] = {{"bounds", json::array({vec_json(sc.world.lower), vec_json(sc.world.upper)})}};
  if (team) j["vehicles"] = {{"count", sc.team.count}, {"min_separation", sc.team.min_separation}};

  const PlannerSettings& p = sc.planner;
  j["planner"] = {{"horizon", p.horizon},
                  {"dt", p.dt},
                  {"max_outer_iter", p.max_outer_iter},
                  {"max_inner_iter", p.max_inner_iter},
                  {"max_total_iter", p.max_total_iter},
                  {"time_budget_s", p.time_budget_s},
                  {"constraint_tol", p.constraint_tol},
                  {"inner_tol", p.inner_tol},
                  {"penalty_init", p.penalty_init},
                  {"input_penalty_init", p.input_penalty_init},
                  {"penalty_scale", p.penalty_scale},
                  {"penalty_max", p.penalty_max},
                  {"near_active", p.near_active},
                  {"margin", p.margin},
                  {"huber_radius", p.huber_radius},
                  {"min_tension_ratio", p.min_tension_ratio},
                  {"constraint_substep", p.constraint_substep},
                  {"minkowski", p.minkowski == MinkowskiMethod::TraceMin ? "trace_min" : "directional"},
                  {"goal_tolerance", p.goal_tolerance},
                  {"goal_speed_tolerance", p.goal_speed_tolerance},
                  {"max_duration", p.max_duration},
                  {"q_diag", arr_json(p.q_diag)},
                  {"l_diag", arr_json(p.l_diag)},
                  {"r_diag", arr_json(p.r_diag)}};
  const ControllerSettings& c = sc.controller;
  j["controller"] = {{"dt", c.dt},
                     {"horizon_min", c.horizon_min},
                     {"horizon_max", c.horizon_max},
                     {"k_adaptive", c.k_adaptive},
                     {"max_iter", c.max_iter},
                     {"input_delay", c.input_delay},
                     {"max_line_search", c.max_line_search},
                     {"k_line", c.k_line},
                     {"stop_tol", c.stop_tol},
                     {"min_tension_ratio", c.min_tension_ratio},
                     {"q_diag", arr_json(c.q_diag)},
                     {"l_diag", arr_json(c.l_diag)},
                     {"r_diag", arr_json(c.r_diag)}};
  const SimulationSettings& m = sc.simulation;
  j["simulation"] = {{"duration", m.duration},
                     {"truth_rate", m.truth_rate},
                     {"attitude_rate", m.attitude_rate},
                     {"setpoint_delay", m.setpoint_delay},
                     {"replan_rate", m.replan_rate},
                     {"control_rate", m.control_rate},
                     {"model_planner_delay", m.model_planner_delay},
                     {"planner_latency", m.planner_latency},
                     {"noise_position", m.noise_position},
                     {"noise_velocity", m.noise_velocity},
                     {"noise_attitude", m.noise_attitude},
                     {"noise_cable_angle", m.noise_cable_angle},
                     {"noise_cable_rate", m.noise_cable_rate},
                     {"wind_mean", arr_json(m.wind_mean)},
                     {"wind_gust_std", m.wind_gust_std},
                     {"wind_gust_tau", m.wind_gust_tau},
                     {"mass_mismatch", m.mass_mismatch},
                     {"seed", m.seed},
                     {"goal_tolerance", m.goal_tolerance},
                     {"goal_speed_tolerance", m.goal_speed_tolerance},
                     {"max_slack_duration", m.max_slack_duration}};
  const TeamPlannerSettings& t = sc.team_planner;
  j["team_planner"] = {{"segments", t.segments > 0 ? json(t.segments) : json("auto")},
                       {"segment_duration", t.segment_duration > 0.0 ? json(t.segment_duration) : json("auto")},
                       {"samples", t.samples},
                       {"sector_vertices", t.sector_vertices},
                       {"grid_resolution", t.grid_resolution},
                       {"threads", t.threads},
                       {"seed", t.seed}};
  return j;
}

}  // namespace slung::io
