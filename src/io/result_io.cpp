// Writer for `slung-result/1` JSON (docs/formats.md).
#include "slung/io/result_io.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include <csignal>

#if defined(_WIN32)
#include <process.h>
#define SLUNG_GETPID _getpid
#else
#include <unistd.h>
#define SLUNG_GETPID getpid
#endif

namespace slung::io {
namespace {

using nlohmann::json;

constexpr std::string_view kFormat = "slung-result/1";
constexpr int kSignificantDigits = 9;

// The temporary file of the write in progress, for the signal handler (one write at a time).
char g_temp_path[4096];
volatile std::sig_atomic_t g_temp_set = 0;

void remember_temp(const std::string& tmp) {
  g_temp_set = 0;
  if (tmp.size() >= sizeof g_temp_path) return;  // not remembered: too long to keep
  std::memcpy(g_temp_path, tmp.c_str(), tmp.size() + 1);
  g_temp_set = 1;
}

void forget_temp() { g_temp_set = 0; }

void (*g_write_hook)() = nullptr;

extern "C" void on_fatal_signal(int sig) {
  if (g_temp_set) {
#if defined(_WIN32)
    std::remove(g_temp_path);
#else
    ::unlink(g_temp_path);  // async-signal-safe
#endif
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

/// Rounds to kSignificantDigits significant digits (the JSON dump then prints the shortest
/// representation of the rounded double, so files stay small). Finite values only.
double round_number(double x) {
  if (x == 0.0) return 0.0;
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific, kSignificantDigits - 1);
  double r = x;
  std::from_chars(buf, res.ptr, r);
  return r;
}

/// Applies round_number to every floating-point value of a JSON tree, in place, and collects the
/// JSON paths of non-finite values (left in place for the caller to remove; `null` is only ever
/// written on purpose, for values that do not exist: docs/formats.md).
void round_tree(json& j, std::string& path, std::vector<std::string>& non_finite) {
  if (j.is_number_float()) {
    const double x = j.get<double>();
    if (std::isfinite(x)) {
      j = round_number(x);
    } else if (non_finite.size() < 1000) {
      non_finite.push_back(path.empty() ? "(root)" : path);
    }
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::size_t n = path.size();
      if (n) path += '.';
      path += it.key();
      round_tree(it.value(), path, non_finite);
      path.resize(n);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::size_t n = path.size();
      path += '[';
      path += std::to_string(i);
      path += ']';
      round_tree(j[i], path, non_finite);
      path.resize(n);
    }
  }
}

void round_tree(json& j) {
  std::string path;
  std::vector<std::string> non_finite;
  round_tree(j, path, non_finite);
  if (!non_finite.empty())
    throw std::domain_error(fmt::format("non-finite value at {} ({} in all)", non_finite.front(), non_finite.size()));
}

/// Removes every non-finite number of a tree: object members are erased, arrays that hold one
/// are emptied (a trajectory array with a hole would no longer line up with `t`).
bool strip_non_finite(json& j) {
  if (j.is_number_float()) return !std::isfinite(j.get<double>());
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      if (strip_non_finite(it.value())) it = j.erase(it);
      else ++it;
    }
  } else if (j.is_array()) {
    bool bad = false;
    for (auto& e : j) bad = strip_non_finite(e) || bad;
    if (bad) return true;
  }
  return false;
}

json vec3_list(const std::vector<Vec3>& v) {
  json a = json::array();
  for (const Vec3& p : v) a.push_back(json::array({p.x(), p.y(), p.z()}));
  return a;
}

json quat_list(const std::vector<Quat>& v) {
  json a = json::array();
  for (const Quat& q : v) a.push_back(json::array({q.w(), q.x(), q.y(), q.z()}));
  return a;
}

json double_list(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(x);
  return a;
}

/// Every per-sample array is either empty (not recorded) or as long as `t`.
void check_length(std::size_t n, std::size_t expected, const std::string& what) {
  if (n != 0 && n != expected) {
    throw std::logic_error(fmt::format("trajectory {}: {} samples, but t has {}", what, n, expected));
  }
}

json trajectory_json(const Trajectory& tr) {
  const std::size_t n = tr.t.size();
  check_length(tr.load_position.size(), n, "load.position");
  check_length(tr.load_velocity.size(), n, "load.velocity");
  json j;
  j["t"] = double_list(tr.t);
  j["load"] = {{"position", vec3_list(tr.load_position)}, {"velocity", vec3_list(tr.load_velocity)}};
  json vehicles = json::array();
  for (std::size_t i = 0; i < tr.vehicles.size(); ++i) {
    const VehicleTrack& v = tr.vehicles[i];
    const std::string name = fmt::format("vehicles[{}]", i);
    check_length(v.position.size(), n, name + ".position");
    check_length(v.velocity.size(), n, name + ".velocity");
    check_length(v.attitude.size(), n, name + ".attitude_wxyz");
    check_length(v.thrust.size(), n, name + ".thrust");
    vehicles.push_back({{"position", vec3_list(v.position)},
                        {"velocity", vec3_list(v.velocity)},
                        {"attitude_wxyz", quat_list(v.attitude)},
                        {"thrust", double_list(v.thrust)}});
  }
  j["vehicles"] = std::move(vehicles);
  json cables = json::array();
  for (std::size_t i = 0; i < tr.cables.size(); ++i) {
    check_length(tr.cables[i].tension.size(), n, fmt::format("cables[{}].tension", i));
    cables.push_back({{"tension", vec3_list(tr.cables[i].tension)}});
  }
  j["cables"] = std::move(cables);
  return j;
}

}  // namespace

json trajectory_to_json(const Trajectory& tr) {
  json j = trajectory_json(tr);
  round_tree(j);
  return j;
}

json result_to_json(const Result& r) {
  json j;
  j["format"] = kFormat;
  j["system"] = r.system;
  j["command"] = r.command;
  j["status"] = std::string(to_string(r.status));
  j["message"] = r.message;
  j["timing"] = r.timing.is_null() ? json::object() : r.timing;
  j["metrics"] = r.metrics.is_null() ? json::object() : r.metrics;
  j["scenario"] = r.scenario.is_null() ? json::object() : r.scenario;
  j["trajectory"] = trajectory_json(r.trajectory);
  if (r.reference) j["reference"] = trajectory_json(*r.reference);
  if (!r.extras.is_null()) {
    if (!r.extras.is_object()) throw std::logic_error("Result::extras must be a JSON object");
    // Standard keys are reserved even when absent from this result ("reference").
    static constexpr std::string_view kReserved[] = {"format",   "system",   "command",    "status",   "message",
                                                      "timing",   "metrics",  "scenario",   "trajectory", "reference"};
    for (const auto& [key, value] : r.extras.items()) {
      for (std::string_view reserved : kReserved) {
        if (key == reserved) throw std::logic_error(fmt::format("Result::extras key '{}' collides with a standard key", key));
      }
      j[key] = value;
    }
  }
  std::string path;
  std::vector<std::string> non_finite;
  round_tree(j, path, non_finite);
  if (!non_finite.empty()) {
    // The backstop behind the stages' own checks: a result never carries NaN or Inf (nor a null
    // in their place). The values are removed (a trajectory with one is emptied), the status
    // becomes numerical_error and the message names where they were.
    std::string where;
    for (std::size_t i = 0; i < non_finite.size() && i < 5; ++i) where += (i ? ", " : "") + non_finite[i];
    if (non_finite.size() > 5) where += fmt::format(" and {} more", non_finite.size() - 5);
    for (const std::string tr : {"trajectory", "reference"}) {
      for (const std::string& p : non_finite) {
        if (p.compare(0, tr.size(), tr) == 0 && (p.size() == tr.size() || p[tr.size()] == '.')) {
          j[tr] = trajectory_json(Trajectory{});
          break;
        }
      }
    }
    strip_non_finite(j);
    j["status"] = std::string(to_string(Status::NumericalError));
    j["message"] = fmt::format("{}: non-finite value(s) at {} (removed); the {} had reported {}: {}", r.command, where,
                               r.command, to_string(r.status), r.message);
  }
  return j;
}

namespace detail {
void set_write_hook_for_tests(void (*hook)()) { g_write_hook = hook; }
}  // namespace detail

void install_temp_file_cleanup() {
  std::signal(SIGINT, on_fatal_signal);
  std::signal(SIGTERM, on_fatal_signal);
#if !defined(_WIN32)
  std::signal(SIGHUP, on_fatal_signal);
#endif
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  if (path == "-") {  // standard output
    const bool ok = (contents.empty() || std::fwrite(contents.data(), 1, contents.size(), stdout) == contents.size()) &&
                    std::fflush(stdout) == 0;
    if (!ok) throw std::runtime_error(fmt::format("cannot write to standard output: {}", std::strerror(errno)));
    return;
  }
  // An existing file that is not a regular one (/dev/stdout, a pipe): written in place, there is
  // nothing to replace atomically.
  {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) &&
        !std::filesystem::is_directory(st)) {
      std::FILE* f = std::fopen(path.c_str(), "wb");
      if (!f) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
      const bool ok = (contents.empty() || std::fwrite(contents.data(), 1, contents.size(), f) == contents.size()) &&
                      std::fflush(f) == 0;
      const int err = errno;
      if (std::fclose(f) != 0 || !ok) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
      return;
    }
  }
  const std::string tmp = fmt::format("{}.tmp.{}", path, static_cast<long>(SLUNG_GETPID()));
  remember_temp(tmp);  // before it exists: a signal between fopen and the store would leave it
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    forget_temp();
    throw std::runtime_error(fmt::format("cannot write '{}': cannot create temporary file '{}': {}", path, tmp,
                                         std::strerror(errno)));
  }
  const std::size_t written = contents.empty() ? 0 : std::fwrite(contents.data(), 1, contents.size(), f);
  bool ok = written == contents.size();
  int err = ok ? 0 : errno;
  if (ok && std::fflush(f) != 0) {
    ok = false;
    err = errno;
  }
#if !defined(_WIN32)
  if (ok && ::fsync(fileno(f)) != 0 && errno != EINVAL && errno != EROFS) {  // EINVAL: e.g. pipes, /dev/null
    ok = false;
    err = errno;
  }
#endif
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (ok && g_write_hook) g_write_hook();
  if (ok && std::rename(tmp.c_str(), path.c_str()) != 0) {
    ok = false;
    err = errno;
  }
  if (!ok) std::remove(tmp.c_str());
  forget_temp();
  if (!ok) throw std::runtime_error(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
}

void write_result(const std::string& path, const Result& r) { write_file_atomic(path, result_to_json(r).dump() + "\n"); }

}  // namespace slung::io
