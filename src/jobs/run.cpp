// The CLI's plan and simulate entry points (slung/jobs/run.hpp), shared with the Python bindings.
#include "slung/jobs/run.hpp"

#include <fmt/format.h>

#include "slung/core/error.hpp"
#include "slung/jobs/single.hpp"
#include "slung/jobs/team.hpp"

namespace slung::jobs {

namespace {

Result with_scenario(Result r, const Scenario& sc) {
  r.scenario = sc;
  return r;
}

/// Runs f; an InvalidInput raised by a check after reading names the scenario file.
template <class F>
auto naming_file(const std::string& file, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InvalidFileInput&) {
    throw;
  } catch (const InvalidInput& e) {
    if (!e.field().empty() && e.field().rfind("--", 0) == 0) throw;  // a command-line option
    throw InvalidFileInput(file, e.field(), e.reason());
  }
}

}  // namespace

Result run_plan(const Scenario& sc, const std::string& file) {
  return naming_file(file, [&] {
    if (sc.system == SystemKind::Team) return with_scenario(plan_team(sc), sc);
    return with_scenario(plan_single(sc), sc);
  });
}

Result run_simulate(const Scenario& sc, std::uint64_t seed, const std::string& baseline, const std::string& file) {
  if (!baseline.empty() && baseline != "formation" && baseline != "formation_static")
    throw InvalidInput("--baseline",
                       fmt::format("unknown baseline '{}' (expected 'formation' or 'formation_static')", baseline));
  if (sc.system != SystemKind::Team && !baseline.empty())
    throw InvalidInput("--baseline", "only team scenarios have a formation baseline");
  return naming_file(file, [&] {
    if (sc.system == SystemKind::Team) return with_scenario(simulate_team(sc, seed, baseline), sc);
    return with_scenario(simulate_single(sc, seed), sc);
  });
}

nlohmann::json run_bench(const Scenario& sc, int repeats, const std::string& file) {
  return naming_file(file, [&] {
    return sc.system == SystemKind::Team ? bench_team(sc, repeats) : bench_single(sc, repeats);
  });
}

}  // namespace slung::jobs
