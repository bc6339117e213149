// The settings tables (slung/core/settings_table.hpp) drive the reader, validate(), the writer and
// the docs: every field set to a non-default value survives scenario_to_json -> parse_scenario,
// every range is enforced with the dotted key, and docs/formats.md holds the generated tables.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "slung/core/error.hpp"
#include "slung/core/settings_table.hpp"
#include "slung/io/scenario_io.hpp"

namespace slung {
namespace {

using settings::Field;
using settings::section_of;

// GCC 12 reports -Warray-bounds in Perturb's list case instantiated for a settings struct
// that has no list member (a variant alternative that is never held): a false positive.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

// A value in the field's range that differs from `d` (the default).
double other_number(const settings::Range& r, double d, bool integer) {
  const double cands[] = {d * 1.25, d + (integer ? 1.0 : 0.5), d - (integer ? 1.0 : 0.5), d * 0.8};
  for (double c : cands) {
    const double v = integer ? std::round(c) : c;
    if (v != d && r.contains(v)) return v;
  }
  ADD_FAILURE() << "no other value in range " << r.describe() << " for default " << d;
  return d;
}

// Sets every field of `s` to a value that is not its default (and marks `given` flags).
template <class S>
struct Perturb {
  const Field<S>& f;
  S& s;
  void operator()(double S::* m) const { s.*m = other_number(f.range, s.*m, false); }
  void operator()(int S::* m) const {
    s.*m = static_cast<int>(other_number(f.range, s.*m, true));
  }
  void operator()(std::uint64_t S::* m) const { s.*m = s.*m + 12345; }
  void operator()(bool S::* m) const { s.*m = !(s.*m); }
  template <std::size_t N>
  void operator()(std::array<double, N> S::* m) const {
    for (std::size_t i = 0; i < N; ++i) (s.*m)[i] = other_number(f.range, (s.*m)[i], false) + 0.001 * i;
  }
  void operator()(MinkowskiMethod S::* m) const {
    for (const settings::Choice& c : f.choices)
      if (c.value != static_cast<int>(s.*m)) {
        s.*m = static_cast<MinkowskiMethod>(c.value);
        return;
      }
  }
  void operator()(std::string S::* m) const { s.*m += "x"; }
};

template <class S>
S all_non_default() {
  S s{};
  for (const Field<S>& f : section_of<S>().fields) {
    std::visit(Perturb<S>{f, s}, f.member);
    if (f.given) s.*f.given = true;
  }
  return s;
}

template <class S>
void expect_same(const S& a, const S& b) {
  const S d{};
  for (const Field<S>& f : section_of<S>().fields) {
    const std::string key = std::string(section_of<S>().name) + "." + std::string(f.key);
    // value_text prints the shortest form that reads back exactly: equal text, equal values.
    EXPECT_EQ(settings::value_text(f, a), settings::value_text(f, b)) << key;
    EXPECT_NE(settings::value_text(f, a), settings::value_text(f, d)) << key << " was not set to a non-default value";
    if (f.given) {
      EXPECT_TRUE(b.*f.given) << key;
    }
  }
}

Scenario base_scenario() {
  return io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/gap.yaml");
}

TEST(SettingsTable, EveryFieldSetToANonDefaultValueRoundTrips) {
  Scenario sc = base_scenario();
  sc.planner = all_non_default<PlannerSettings>();
  sc.controller = all_non_default<ControllerSettings>();
  sc.simulation = all_non_default<SimulationSettings>();
  sc.team_planner = all_non_default<TeamPlannerSettings>();
  ASSERT_NO_THROW(settings::validate(sc.planner));
  ASSERT_NO_THROW(settings::validate(sc.controller));
  ASSERT_NO_THROW(settings::validate(sc.simulation));
  ASSERT_NO_THROW(settings::validate(sc.team_planner));
  const Scenario back = io::parse_scenario(io::scenario_to_json(sc).dump(), "round_trip.json");
  expect_same(sc.planner, back.planner);
  expect_same(sc.controller, back.controller);
  expect_same(sc.simulation, back.simulation);
  expect_same(sc.team_planner, back.team_planner);
}

TEST(SettingsTable, DefaultsAreValidAndAutoIsWrittenAsAuto) {
  EXPECT_NO_THROW(settings::validate(PlannerSettings{}));
  EXPECT_NO_THROW(settings::validate(ControllerSettings{}));
  EXPECT_NO_THROW(settings::validate(SimulationSettings{}));
  EXPECT_NO_THROW(settings::validate(TeamPlannerSettings{}));
  const auto j = io::scenario_to_json(base_scenario());
  EXPECT_EQ(j["team_planner"]["segments"], "auto");
  EXPECT_EQ(j["team_planner"]["segment_duration"], "auto");
  EXPECT_EQ(j["planner"].size(), section_of<PlannerSettings>().fields.size());
}

// Every range end is enforced by the reader and by validate(), naming the key.
template <class S>
void check_ranges(const char* label) {
  const std::string scenario_text = [] {
    std::ifstream in(std::string(SLUNG_SOURCE_DIR) + "/examples/gap.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  const auto& sec = section_of<S>();
  int checked = 0;
  for (const Field<S>& f : sec.fields) {
    const bool is_double = std::holds_alternative<double S::*>(f.member);
    const bool is_int = std::holds_alternative<int S::*>(f.member);
    if (!is_double && !is_int) continue;
    const std::string key = std::string(sec.name) + "." + std::string(f.key);
    std::vector<double> outside;
    if (std::isfinite(f.range.lo)) outside.push_back(f.range.lo_open ? f.range.lo : f.range.lo - 1.0);
    if (std::isfinite(f.range.hi)) outside.push_back(f.range.hi_open ? f.range.hi : f.range.hi + 1.0);
    for (double v : outside) {
      if (f.auto_zero && v == 0.0) continue;
      if (is_int && v != std::round(v)) continue;
      S s{};
      std::visit([&](auto m) {
        using T = std::remove_reference_t<decltype(s.*m)>;
        if constexpr (std::is_arithmetic_v<T>) s.*m = static_cast<T>(v);
      }, f.member);
      try {
        settings::validate(s);
        ADD_FAILURE() << key << " = " << v << " passed validate()";
      } catch (const InvalidInput& e) {
        EXPECT_EQ(e.field(), key);
      }
      YAML::Node root = YAML::Load(scenario_text);
      root[std::string(sec.name)][std::string(f.key)] = v;
      YAML::Emitter out;
      out << root;
      try {
        io::parse_scenario(out.c_str(), "range.yaml");
        ADD_FAILURE() << key << " = " << v << " was read";
      } catch (const InvalidInput& e) {
        EXPECT_EQ(e.field(), key) << e.what();
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 3) << label;
}

TEST(SettingsTable, RangesAreEnforcedNamingTheKey) {
  check_ranges<PlannerSettings>("planner");
  check_ranges<ControllerSettings>("controller");
  check_ranges<SimulationSettings>("simulation");
  check_ranges<TeamPlannerSettings>("team_planner");
}

TEST(SettingsTable, KeyOfNamesTheMember) {
  EXPECT_EQ(settings::key_of(&PlannerSettings::dt), "planner.dt");
  EXPECT_EQ(settings::key_of(&ControllerSettings::dt), "controller.dt");
  EXPECT_EQ(settings::key_of(&SimulationSettings::wind_mean), "simulation.wind_mean");
  EXPECT_EQ(settings::key_of(&TeamPlannerSettings::segments), "team_planner.segments");
}

TEST(SettingsTable, RelationsNameTheDependentKey) {
  PlannerSettings p;
  p.constraint_substep = 2 * p.dt;
  try {
    settings::validate(p);
    ADD_FAILURE();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "planner.constraint_substep");
  }
  ControllerSettings c;
  c.horizon_max = c.horizon_min - 1;
  EXPECT_THROW(settings::validate(c), InvalidInput);
  SimulationSettings m;
  m.attitude_rate = m.truth_rate + 1;
  EXPECT_THROW(settings::validate(m), InvalidInput);
  TeamPlannerSettings t;
  t.segments = 100;
  t.segment_duration = 40;
  EXPECT_THROW(settings::validate(t), InvalidInput);
}

// No file under src/ other than the table spells a dotted settings key: messages go through
// key_of(), so a renamed field cannot leave a stale copy behind.
template <class S>
void expect_no_copies(const std::vector<std::pair<std::string, std::string>>& files) {
  const auto& sec = section_of<S>();
  for (const Field<S>& f : sec.fields) {
    const std::string needle = fmt::format("\"{}.{}", sec.name, f.key);
    for (const auto& [name, text] : files)
      EXPECT_EQ(text.find(needle), std::string::npos) << name << " spells " << needle << "\"";
  }
}

TEST(SettingsTable, NoSourceFileSpellsADottedSettingsKey) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SLUNG_SOURCE_DIR) + "/src")) {
    if (!e.is_regular_file() || e.path().filename() == "settings_table.cpp") continue;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    files.emplace_back(e.path().string(), ss.str());
  }
  ASSERT_GT(files.size(), 20u);
  expect_no_copies<PlannerSettings>(files);
  expect_no_copies<ControllerSettings>(files);
  expect_no_copies<SimulationSettings>(files);
  expect_no_copies<TeamPlannerSettings>(files);
  expect_no_copies<SceneMapSettings>(files);
}

// docs/formats.md holds the generated tables between `<!-- settings:NAME -->` and
// `<!-- /settings:NAME -->`. SLUNG_UPDATE_DOCS=1 rewrites them.
template <class S>
void sync_docs(std::string& doc, bool update) {
  const std::string name(section_of<S>().name);
  const std::string open = "<!-- settings:" + name + " -->\n", close = "<!-- /settings:" + name + " -->";
  const auto a = doc.find(open);
  const auto b = doc.find(close);
  ASSERT_NE(a, std::string::npos) << "docs/formats.md has no " << open;
  ASSERT_NE(b, std::string::npos) << "docs/formats.md has no " << close;
  const std::string want = settings::markdown_table<S>();
  const std::string have = doc.substr(a + open.size(), b - a - open.size());
  if (update) {
    doc.replace(a + open.size(), b - a - open.size(), want);
  } else {
    EXPECT_EQ(have, want) << "docs/formats.md's " << name
                          << " table differs from the settings table (regenerate: SLUNG_UPDATE_DOCS=1 "
                             "./build/tests/test_io --gtest_filter='SettingsTable.Docs*')";
  }
}

TEST(SettingsTable, DocsTablesMatchTheSettingsTables) {
  const std::string path = std::string(SLUNG_SOURCE_DIR) + "/docs/formats.md";
  std::string doc;
  {
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    std::stringstream ss;
    ss << in.rdbuf();
    doc = ss.str();
  }
  const char* env = std::getenv("SLUNG_UPDATE_DOCS");
  const bool update = env && std::string(env) == "1";
  sync_docs<PlannerSettings>(doc, update);
  sync_docs<ControllerSettings>(doc, update);
  sync_docs<SimulationSettings>(doc, update);
  sync_docs<TeamPlannerSettings>(doc, update);
  sync_docs<SceneMapSettings>(doc, update);
  if (update) std::ofstream(path) << doc;
}

}  // namespace
}  // namespace slung
