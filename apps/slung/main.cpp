// slung command-line program: parse arguments -> public API -> write/print. Nothing else.
// Exit codes: 0 success; 1 the planner or the flight failed (the result file is still written);
// 2 invalid input (nothing written); 3 an I/O or internal error.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cerrno>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <vector>

#include <unistd.h>

#include <fmt/format.h>

#include "demo_scenario.hpp"
#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"
#include "slung/geometry/voxelize.hpp"
#include "slung/io/result_io.hpp"
#include "slung/map/readers.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/view/view.hpp"
#include "slung/jobs/run.hpp"

namespace {

constexpr int kExitOk = 0, kExitFailed = 1, kExitInvalid = 2, kExitError = 3;

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

bool same_file(const std::string& a, const std::string& b);

/// Writes the result (and its page); returns the status as written, which is numerical_error
/// when the writer had to remove non-finite values (docs/formats.md).
std::string write_outputs(const slung::Result& r, const std::string& out, const std::string& html) {
  const nlohmann::json j = slung::io::result_to_json(r);
  try {
    slung::io::write_file_atomic(out, j.dump());
    if (!html.empty()) slung::io::write_file_atomic(html, slung::view::render_view_html(j));
  } catch (const std::exception& e) {
    throw IoError(e.what());
  }
  return j["status"].get<std::string>();
}

int finish(const slung::Result& r, const std::string& out, const std::string& html, bool ok) {
  if (write_outputs(r, out, html) != slung::to_string(r.status)) {  // non-finite values removed
    ok = false;
    std::cerr << "error: the result held non-finite values; written as numerical_error (see its message)\n";
  }
  // With -o - (or /dev/stdout) the JSON owns standard output: the summary goes to standard error.
  const bool to_stdout = out == "-" || out == "/dev/stdout" || same_file(out, "/dev/stdout");
  std::ostream& log = to_stdout ? std::cerr : std::cout;
  log << fmt::format("{}: {} — {}\nwrote {}\n", r.command, slung::to_string(r.status), r.message,
                     out == "-" ? "the result to standard output" : out);
  if (!html.empty()) log << "wrote " << html << "\n";
  return ok ? kExitOk : kExitFailed;
}

void require_output_dir(const std::string& path, const char* what) {
  const auto dir = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(dir))
    throw slung::InvalidInput(what, fmt::format("folder '{}' does not exist", dir.string()));
  if (std::filesystem::is_directory(path))
    throw slung::InvalidInput(what, fmt::format("'{}' is a folder, not a file", path));
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec)) return std::filesystem::equivalent(a, b, ec);
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

/// Every output is checked before any work: its folder exists, it is not a folder, the outputs are
/// different files, and none of them is the input (which it would overwrite).
void check_outputs(const std::string& input, const std::string& out, const std::string& html) {
  if (html == "-") throw slung::InvalidInput("--html", "standard output ('-') is for --output only");
  if (out != "-") require_output_dir(out, "--output");
  if (out != "-" && same_file(out, input))
    throw slung::InvalidInput("--output", fmt::format("'{}' is the input file itself (it would be overwritten)", out));
  if (html.empty()) return;
  require_output_dir(html, "--html");
  if (same_file(html, input))
    throw slung::InvalidInput("--html", fmt::format("'{}' is the input file itself (it would be overwritten)", html));
  if (out != "-" && same_file(html, out))
    throw slung::InvalidInput("--html", fmt::format("'{}' is also the --output file", html));
}

/// `slung identify ...`: runs the Python package's identification (slung.identify, docs/identify.md)
/// in place of this process, with the interpreter $SLUNG_PYTHON (default python3 on PATH). Returns
/// only when that interpreter cannot be started (exit 3); without the package, it exits 3 itself.
int run_identify(const std::vector<std::string>& args) {
  const char* env = std::getenv("SLUNG_PYTHON");
  const std::string python = env && *env ? env : "python3";
  static const char* kLauncher =
      "import sys\n"
      "try:\n"
      "    import slung.identify as m\n"
      "except ImportError as e:\n"
      "    sys.stderr.write('error: slung identify needs the Python package slung for ' + sys.executable + "
      "' (' + str(e) + '): pip install . in a virtual environment (docs/python.md), or set SLUNG_PYTHON\\n')\n"
      "    sys.exit(3)\n"
      "sys.exit(m.main(sys.argv[1:], prog='slung identify'))\n";
  std::vector<std::string> argv_s{python, "-c", kLauncher};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv_c;
  for (std::string& a : argv_s) argv_c.push_back(a.data());
  argv_c.push_back(nullptr);
  std::cout.flush();
  execvp(argv_c[0], argv_c.data());
  std::cerr << fmt::format("error: slung identify runs the Python package slung with '{}' (SLUNG_PYTHON): cannot start it: {}\n",
                           python, std::strerror(errno));
  return kExitError;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"slung: plan and fly multirotors carrying a cable-suspended load"};
  app.require_subcommand(1);
  std::string scenario, out = "result.json", html, baseline, view_in, view_out = "view.html", demo_dir = "slung-demo";
  std::uint64_t seed = 0;
  bool seed_given = false;
  int repeats = 20;

  // Wall-time budgets (docs/formats.md, "Wall-time budgets"): at least 10x the typical runs and
  // 5x the slowest measured, so that normal results are decided by iteration budgets.
  double plan_limit = 60.0, simulate_limit = 600.0, demo_limit = 600.0, bench_limit = 600.0;
  auto time_limit = [](CLI::App* cmd, double& v) {
    cmd->add_option("--time-limit", v, fmt::format("wall-time budget [s] (default {}); then status time_limit", v))
        ->check(CLI::Range(0.001, 1e6));
  };

  auto* plan = app.add_subcommand("plan", "plan a trajectory for a scenario and write the result JSON");
  plan->add_option("scenario", scenario, "scenario YAML (slung-scenario/1)")->required();
  plan->add_option("-o,--output", out, "result JSON (slung-result/1; '-' = standard output)");
  time_limit(plan, plan_limit);
  plan->add_option("--html", html, "also write a self-contained HTML viewer page");

  auto* simulate = app.add_subcommand("simulate", "fly the closed loop against the truth model");
  simulate->add_option("scenario", scenario, "scenario YAML")->required();
  simulate->add_option("-o,--output", out, "result JSON ('-' = standard output)");
  time_limit(simulate, simulate_limit);
  std::string seed_text;
  simulate->add_option("--seed", seed_text, "random seed for noise, wind and mass mismatch, 0 .. 2^64-1 (default: scenario's)")
      ->each([&](const std::string&) { seed_given = true; });
  simulate->add_option("--html", html, "also write a self-contained HTML viewer page");
  simulate->add_option("--baseline", baseline, "team only: 'formation' flies the formation baseline (seed 4.2.4, after its ref. [45]); 'formation_static' the simplified stand-in");

  auto* demo = app.add_subcommand("demo", "plan and fly the built-in gap scenario; write results and a page");
  demo->add_option("-d,--dir", demo_dir, "output folder (created)");
  time_limit(demo, demo_limit);

  auto* bench = app.add_subcommand("bench", "time the planner and the MPC on a scenario; print JSON");
  bench->add_option("scenario", scenario, "scenario YAML")->required();
  bench->add_option("-n,--repeats", repeats, "cold solves to time")->check(CLI::Range(1, 10000));
  time_limit(bench, bench_limit);

  std::string vox_out;
  double vox_res = 0.1;
  auto* voxelize = app.add_subcommand("voxelize", "write an OctoMap (.bt) of a scenario's obstacles (docs/maps.md)");
  voxelize->add_option("scenario", scenario, "scenario YAML")->required();
  voxelize->add_option("-o,--output", vox_out, "OctoMap file to write (.bt)")->required();
  voxelize->add_option("--resolution", vox_res, "voxel edge [m] (default 0.1)")->check(CLI::Range(0.01, 10.0));

  auto* view = app.add_subcommand("view", "write a self-contained HTML page for a result JSON");
  view->add_option("result", view_in, "result JSON (slung-result/1)")->required();
  view->add_option("-o,--output", view_out, "HTML file to write ('-' = standard output)");

  auto* identify = app.add_subcommand(
      "identify", "fit the attitude-response models to a flight log (ULog or CSV) and write the scenario block "
                  "(the Python package slung; `slung identify --help`, docs/identify.md)");
  identify->prefix_command();   // every argument goes to slung.identify, --help included
  identify->set_help_flag();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitInvalid;
  }

  if (*identify) return run_identify(identify->remaining());

  slung::io::install_temp_file_cleanup();
  try {
    if (*plan) {
      const slung::Scenario sc = slung::io::load_scenario(scenario);
      check_outputs(scenario, out, html);
      slung::set_command_time_limit(plan_limit);
      const slung::Result r = slung::jobs::run_plan(sc, scenario);
      return finish(r, out, html, r.status == slung::Status::Solved);
    }
    if (*simulate) {
      if (seed_given) {  // digits only: CLI11 would wrap -1 to 2^64 - 1 and cut larger values
        const char* b = seed_text.data();
        const char* e = b + seed_text.size();
        const auto [p, ec] = std::from_chars(b, e, seed);
        if (seed_text.empty() || seed_text.front() == '-' || seed_text.front() == '+' || ec != std::errc{} || p != e)
          throw slung::InvalidInput("--seed", fmt::format("must be an integer in [0, 2^64 - 1], got '{}'", seed_text));
      }
      slung::Scenario sc = slung::io::load_scenario(scenario);
      check_outputs(scenario, out, html);
      slung::set_command_time_limit(simulate_limit);
      const slung::Result r = slung::jobs::run_simulate(sc, seed_given ? seed : sc.simulation.seed, baseline, scenario);
      return finish(r, out, html, r.status == slung::Status::Reached);
    }
    if (*demo) {
      const slung::Scenario sc = slung::io::parse_scenario(kDemoScenarioYaml, "<built-in gap scenario>");
      std::filesystem::create_directories(demo_dir);
      const std::string plan_json = (std::filesystem::path(demo_dir) / "gap_plan.json").string();
      const std::string sim_json = (std::filesystem::path(demo_dir) / "gap_simulate.json").string();
      const std::string page = (std::filesystem::path(demo_dir) / "gap_simulate.html").string();
      std::cout << "slung demo: the seed's gap scenario (examples/gap.yaml)\n";
      slung::set_command_time_limit(demo_limit);
      const slung::Result p = slung::jobs::run_plan(sc, sc.source);
      const std::string p_status = write_outputs(p, plan_json, "");
      const auto* p_timing = p.timing_as<slung::SinglePlanTiming>();
      std::cout << fmt::format("plan: {} — {} ({:.1f} ms)\nwrote {}\n", p_status, p.message,
                               p_timing ? p_timing->planner_ms : 0.0, plan_json);
      const slung::Result s = slung::jobs::run_simulate(sc, sc.simulation.seed, "", sc.source);
      const bool have_view = slung::view::viewer_available();
      const std::string s_status = write_outputs(s, sim_json, have_view ? page : "");
      const double nan = std::numeric_limits<double>::quiet_NaN();
      const auto* m = s.metrics_as<slung::SingleSimMetrics>();
      std::cout << fmt::format("simulate: {} — {}\n  load RMSE {:.3f} m, vehicle RMSE {:.3f} m, min tension {:.2f} N\n",
                               s_status, s.message, m ? m->load_rmse : nan, m ? m->vehicle_rmse : nan,
                               m ? m->min_cable_tension : nan);
      std::cout << "wrote " << sim_json << "\n";
      if (have_view) std::cout << "view: " << std::filesystem::absolute(page).string() << "\n";
      else std::cout << "(this build has no HTML viewer; rebuild with npm available)\n";
      return (p_status == "solved" && s_status == "reached") ? kExitOk : kExitFailed;
    }
    if (*bench) {
      const slung::Scenario sc = slung::io::load_scenario(scenario);
      slung::set_command_time_limit(bench_limit);
      const nlohmann::json j = slung::jobs::run_bench(sc, repeats, scenario);
      std::cout << j.dump(2) << "\n";
      if (j.value("time_limit_reached", false)) {
        std::cerr << fmt::format("bench: the time limit ({} s, --time-limit) was reached; fewer repeats timed\n",
                                 bench_limit);
        return kExitFailed;
      }
      return kExitOk;
    }
    if (*voxelize) {
      const slung::Scenario sc = slung::io::load_scenario(scenario);
      check_outputs(scenario, vox_out, "");
      const std::vector<slung::Vec3> cells = slung::geometry::occupied_voxels(sc, vox_res);
      try {
        slung::io::write_file_atomic(vox_out, slung::map::octomap_bt(cells, vox_res));
      } catch (const std::exception& e) {
        throw IoError(e.what());
      }
      std::cout << fmt::format("wrote {} ({} occupied voxels of {} m)\n", vox_out, cells.size(), vox_res);
      return kExitOk;
    }
    if (*view) {
      // Parsed with a nesting limit and checked against slung-result/1: a malformed result is
      // exit 2 naming the JSON path, not a broken page.
      const nlohmann::json j = slung::io::load_result(view_in);
      check_outputs(view_in, view_out, "");
      try {
        slung::io::write_file_atomic(view_out, slung::view::render_view_html(j));
      } catch (const std::exception& e) {
        throw IoError(e.what());
      }
      (view_out == "-" ? std::cerr : std::cout) << "wrote " << (view_out == "-" ? "the page to standard output" : view_out) << "\n";
      return kExitOk;
    }
  } catch (const slung::InvalidInput& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitInvalid;
  } catch (const IoError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitError;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return kExitError;
  }
  return kExitOk;
}
