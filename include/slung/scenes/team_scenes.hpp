#pragma once
// Seeded generators of team scenes (the families of docs/team_benchmark.md), for the benchmarks,
// the test suite and `slung scene`. Each scene is written as `slung-scenario/1` YAML text and
// parsed by the ordinary reader, so it is exactly what a user's file with the same text would be.
// Seeds are reproducible on every platform (slung::Random, one stream per (family, seed)).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slung/core/scenario.hpp"

namespace slung::scenes {

enum class TeamFamily {
  Cylinders,       // (a) 12 m move, 2-6 vertical cylinders r 0.3-0.5 m, pairs >= 2 m apart; 3-5 vehicles
  CylindersTight,  // (b) the same with pairs >= 1.6 m apart; 3 vehicles
  Six,             // (c) the same with pairs >= 2.5 m apart; 6 vehicles
  Passage,         // (d) two walls spanning the world's width and height, passage 1.5-2.5 m, path at an angle
  Free,            // (e) no obstacles, any direction, 2-30 m
  Window,          // (f) two boxes leaving a 1.0-1.5 m window; 2-6 vehicles, start/goal 2-3 m either side
  Forest,          // (f) pillars spanning the height, gaps >= 0.9 m; 2-6 vehicles
};
inline constexpr TeamFamily kAllTeamFamilies[] = {TeamFamily::Cylinders, TeamFamily::CylindersTight,
                                                  TeamFamily::Six,       TeamFamily::Passage,
                                                  TeamFamily::Free,      TeamFamily::Window,
                                                  TeamFamily::Forest};

/// "cylinders" | "cylinders_tight" | "six" | "passage" | "free" | "window" | "forest"
const char* to_string(TeamFamily f);
std::optional<TeamFamily> team_family_from_string(std::string_view name);

struct GeneratedScene {
  std::string yaml;                 // slung-scenario/1 text (the name says family and seed)
  Scenario scenario;                // parse_scenario(yaml)
  int vehicles = 0;
  double min_gap = 0.0;             // [m] narrowest free width between two obstacles (or an obstacle
                                    // and a world wall) that the family's construction guarantees
};

/// The scene of `family` for `seed` (any 64-bit value). `vehicles` > 0 overrides the family's
/// vehicle count (drawn from the seed otherwise).
GeneratedScene generate_team_scene(TeamFamily family, std::uint64_t seed, int vehicles = 0);

}  // namespace slung::scenes
