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
#include <span>
#include <sstream>
#include <string_view>
#include <system_error>
#include <type_traits>

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/core/settings_table.hpp"
#include "slung/geometry/shapes.hpp"
#include "slung/map/point_map.hpp"
#include "slung/map/readers.hpp"

namespace slung::io {
namespace {

constexpr std::string_view kScenarioFormat = "slung-scenario/1";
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
    allow(std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  void allow(std::span<const std::string_view> allowed) const {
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
// Driven by the tables of slung/core/settings_table.hpp: the keys, their types and their ranges
// are written there once.

/// Reads one field's value into `out`, by the member's type.
template <class S>
struct FieldReader {
  const Section& s;
  const settings::Field<S>& f;
  const YAML::Node& n;
  S& out;
  std::string path() const { return s.key_path(f.key); }
  void operator()(double S::* m) const { out.*m = s.ctx().number(n, path()); }
  void operator()(int S::* m) const { out.*m = s.ctx().template integer<int>(n, path()); }
  void operator()(std::uint64_t S::* m) const { out.*m = s.ctx().template integer<std::uint64_t>(n, path()); }
  void operator()(bool S::* m) const { out.*m = s.ctx().boolean(n, path()); }
  template <std::size_t N>
  void operator()(std::array<double, N> S::* m) const {
    out.*m = s.ctx().template numbers<N>(n, path());
  }
  void operator()(std::string S::* m) const { out.*m = s.ctx().string(n, path()); }
  void operator()(MinkowskiMethod S::* m) const {
    const std::string v = s.ctx().string(n, path());
    std::string names;
    for (const settings::Choice& c : f.choices) {
      if (v == c.name) {
        out.*m = static_cast<MinkowskiMethod>(c.value);
        return;
      }
      names += (names.empty() ? "" : " or ") + std::string(c.name);
    }
    s.ctx().fail(path(), fmt::format("unknown value '{}' (expected {})", v, names));
  }
};

/// The settings section of `root` for S, when present (absent: the defaults, already valid).
template <class S>
void parse_settings(const Ctx& ctx, const Section& root, S& out) {
  const settings::Section<S>& table = settings::section_of<S>();
  if (!root.has(table.name)) return;
  const Section s(ctx, root.get(table.name), std::string(table.name));
  std::vector<std::string_view> keys;
  for (const auto& f : table.fields) keys.push_back(f.key);
  s.allow(keys);
  for (const auto& f : table.fields) {
    if (!s.has(f.key)) continue;
    const YAML::Node n = s.get(f.key);
    if (f.auto_zero && n.IsScalar() && n.Scalar() == "auto") {  // also "auto" quoted (the JSON form)
      std::visit([&](auto m) {
        using T = std::remove_reference_t<decltype(out.*m)>;
        if constexpr (std::is_arithmetic_v<T>) out.*m = T{};
      }, f.member);
    } else {
      std::visit(FieldReader<S>{s, f, n, out}, f.member);
      // 0 stands for auto in memory; written out explicitly it is out of range.
      const bool zero = std::visit([&](auto m) {
        using T = std::remove_reference_t<decltype(out.*m)>;
        if constexpr (std::is_arithmetic_v<T>) return out.*m == T{};
        return false;
      }, f.member);
      if (f.auto_zero && zero)
        ctx.fail(s.key_path(f.key), fmt::format("must be auto or {}, got 0", f.range.describe()));
    }
    if (f.given) out.*f.given = true;
  }
  try {
    settings::validate(out);
  } catch (const InvalidInput& e) {
    ctx.fail(e.field(), e.reason());
  }
}
// ---- Physical sections ---------------------------------------------------------------------------

void parse_vehicle(const Ctx& ctx, const YAML::Node& node, SystemKind system, VehicleParams& v, bool& has_thrust) {
  const Section s(ctx, node, "vehicle");
  s.allow({"mass", "radius", "height", "attitude_model", "attitude_response", "thrust_range", "max_tilt_deg",
           "inertia"});
  v.mass = s.required_number("mass");
  v.radius = s.required_number("radius");
  v.height = s.required_number("height");
  s.positive("mass", v.mass);
  s.positive("radius", v.radius);
  s.positive("height", v.height);
  if (s.has("attitude_model")) {
    const std::string m = ctx.string(s.get("attitude_model"), s.key_path("attitude_model"));
    if (m == "first_order") {
      v.attitude_model = AttitudeModel::FirstOrder;
    } else if (m == "time_delay") {
      v.attitude_model = AttitudeModel::TimeDelay;
    } else {
      ctx.fail(s.key_path("attitude_model"), fmt::format("must be first_order or time_delay, got '{}'", m));
    }
    if (system == SystemKind::Team && v.attitude_model == AttitudeModel::TimeDelay)
      ctx.fail(s.key_path("attitude_model"), "time_delay is a single-vehicle planning model (system: team plans with "
                                             "differential flatness; remove the key)");
  }
  // a and b are the first-order model's; the time-delay model needs only its delay (defaulted).
  const bool first_order = v.attitude_model == AttitudeModel::FirstOrder;
  if (system == SystemKind::Single && first_order && !s.has("attitude_response")) {
    ctx.fail(s.key_path("attitude_response"), "required key is missing (system: single, attitude_model: first_order)");
  }
  if (s.has("attitude_response")) {
    const Section a(ctx, s.get("attitude_response"), s.key_path("attitude_response"));
    a.allow({"a", "b", "delay"});
    if (system == SystemKind::Single && first_order) {
      v.attitude_a = a.required_number("a");
      v.attitude_b = a.required_number("b");
    } else {
      a.read("a", v.attitude_a);
      a.read("b", v.attitude_b);
    }
    v.attitude_ab_given = a.has("a") && a.has("b");
    if (a.has("a") != a.has("b"))
      ctx.fail(a.key_path(a.has("a") ? "b" : "a"), "required key is missing (a and b come together)");
    if (!(v.attitude_a < 0.0)) {
      ctx.fail(a.key_path("a"), fmt::format("must be < 0 (a stable attitude response), got {}", v.attitude_a));
    }
    a.positive("b", v.attitude_b);
    a.read("delay", v.attitude_delay);
    if (!(v.attitude_delay > 0.0 && v.attitude_delay <= 1.0))
      ctx.fail(a.key_path("delay"), fmt::format("must be in (0, 1] s, got {}", v.attitude_delay));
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

/// Reads the map the `map:` keys name (paths relative to the scenario file); a problem with the
/// file is an error on its key, naming the file and what is wrong.
void load_map_files(const Ctx& ctx, Scenario& sc) {
  const std::string key = !sc.map.octomap.empty() ? settings::key_of(&SceneMapSettings::octomap)
                                                  : settings::key_of(&SceneMapSettings::point_cloud);
  const std::string base = std::filesystem::path(ctx.source).parent_path().string();
  try {
    sc.point_map = map::load_map(sc.map, base);
    // Indexing: the single planner's obstacles of the map (plan/near_obstacles.hpp).
    if (sc.point_map && sc.system == SystemKind::Single) (void)sc.point_map->obstacles(sc.map.block_size);
  } catch (const InvalidInput& e) {
    ctx.fail(key, e.what());
  } catch (const std::bad_alloc&) {
    ctx.fail(key, "the map does not fit in memory");
  }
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
  if (sc.point_map) {
    const map::PointMap& m = *sc.point_map;
    const std::string what = fmt::format("the map {}", m.source());
    const double dL = m.distance(load);
    if (dL < rL) ctx.fail(field, fmt::format("load (radius {} m) intersects {}: distance {:.4g} m", rL, what, dL));
    if (single) {
      const double dM = m.distance(vehicle);
      if (dM < sc.vehicle.radius)
        ctx.fail(field, fmt::format("vehicle (radius {} m, {} m above the load) intersects {}: distance {:.4g} m",
                                    sc.vehicle.radius, sc.cable.length, what, dM));
      const double dC = m.segment_distance(load, vehicle);
      if (dC < sc.cable.radius)
        ctx.fail(field, fmt::format("vertical cable (radius {} m) intersects {}: distance {:.4g} m", sc.cable.radius, what, dC));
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
  if (format != kScenarioFormat) {
    ctx.fail("format", fmt::format("unsupported format '{}' (this reader accepts '{}')", format, kScenarioFormat));
  }
  s.allow({"format", "name", "system", "gravity", "vehicle", "load", "cable", "start", "goal", "obstacles", "world",
           "vehicles", settings::section_of<PlannerSettings>().name, settings::section_of<ControllerSettings>().name,
           settings::section_of<SimulationSettings>().name, settings::section_of<TeamPlannerSettings>().name,
           settings::section_of<SceneMapSettings>().name});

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

  parse_settings(ctx, s, sc.planner);
  parse_settings(ctx, s, sc.controller);
  parse_settings(ctx, s, sc.simulation);
  parse_settings(ctx, s, sc.team_planner);
  parse_settings(ctx, s, sc.map);
  load_map_files(ctx, sc);
  if (sc.vehicle.attitude_model == AttitudeModel::TimeDelay) {
    try {
      check_delay_step(sc.vehicle.attitude_delay, sc.planner.dt, settings::key_of(&PlannerSettings::dt));
      check_delay_step(sc.vehicle.attitude_delay, sc.controller.dt, settings::key_of(&ControllerSettings::dt));
    } catch (const InvalidInput& e) {
      ctx.fail(e.field(), e.reason());
    }
  }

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

/// A settings section in full, by its table (`auto` fields: "auto" for 0).
template <class S>
void settings_json(nlohmann::json& j, const S& v) {
  using nlohmann::json;
  const settings::Section<S>& table = settings::section_of<S>();
  json o = json::object();
  for (const settings::Field<S>& f : table.fields) {
    o[std::string(f.key)] = std::visit([&](auto m) -> json {
      using T = std::remove_cv_t<std::remove_reference_t<decltype(v.*m)>>;
      if constexpr (sizeof(T) > sizeof(S)) {
        return json();  // no such member in S (a member type of another section; keeps -Warray-bounds quiet)
      } else if constexpr (std::is_same_v<T, MinkowskiMethod>) {
        return std::string(settings::choice_name(f, static_cast<int>(v.*m)));
      } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
        if (f.auto_zero && v.*m == T{}) return "auto";
        return v.*m;
      } else {
        return v.*m;
      }
    }, f.member);
  }
  j[std::string(table.name)] = std::move(o);
}

nlohmann::json vec_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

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
  j["format"] = kScenarioFormat;
  j["name"] = sc.name;
  j["system"] = team ? "team" : "single";
  j["gravity"] = sc.gravity;
  const VehicleParams& v = sc.vehicle;
  j["vehicle"] = {{"mass", v.mass},
                  {"radius", v.radius},
                  {"height", v.height},
                  {"attitude_model", v.attitude_model == AttitudeModel::TimeDelay ? "time_delay" : "first_order"},
                  {"attitude_response", {{"a", v.attitude_a}, {"b", v.attitude_b}, {"delay", v.attitude_delay}}},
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

  settings_json(j, sc.planner);
  settings_json(j, sc.controller);
  settings_json(j, sc.simulation);
  settings_json(j, sc.team_planner);
  if (sc.point_map) {
    // The map's keys with its path resolved (the normalized form is read from anywhere).
    SceneMapSettings m = sc.map;
    (m.octomap.empty() ? m.point_cloud : m.octomap) = sc.point_map->source();
    settings_json(j, m);
    if (!m.octomap.empty()) j["map"].erase("resolution");  // the file's own, not a key
    if (m.octomap.empty()) j["map"].erase("octomap");
    else j["map"].erase("point_cloud");
  }
  return j;
}

}  // namespace slung::io
