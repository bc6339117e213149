#pragma once
// Seeded generators of single-vehicle scenes (the families of docs/planner.md, "Plan to the
// goal"), for the benchmarks and the test suite. Like the team generators, each scene is written
// as `slung-scenario/1` YAML text and parsed by the ordinary reader. Reproducible on every
// platform (slung::Random, one stream per (family, seed)).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "slung/core/scenario.hpp"

namespace slung::scenes {

enum class SingleFamily {
  Free,       // no obstacles, any direction, 0.5-50 m (log-uniform), heights 0.8-3 m
  Obstacles,  // 6-8 m among 1-3 vertical obstacles (ellipsoids or cylinders) near the straight path
  Gap,        // 6-8 m through a horizontal gap of 1.2-1.6 m between two wide bars (the cable must
              // tilt below 1.4 m: the vehicle top to load bottom is 1.4 m)
  Long,       // 10-50 m among 2-8 vertical obstacles spread along the path
};
inline constexpr SingleFamily kAllSingleFamilies[] = {SingleFamily::Free, SingleFamily::Obstacles,
                                                      SingleFamily::Gap, SingleFamily::Long};

/// "free" | "obstacles" | "gap" | "long"
const char* to_string(SingleFamily f);
std::optional<SingleFamily> single_family_from_string(std::string_view name);

struct GeneratedSingleScene {
  std::string yaml;    // slung-scenario/1 text (the name says family and seed)
  Scenario scenario;   // parse_scenario(yaml)
  double distance = 0; // [m] |goal - start|
};

/// The scene of `family` for `seed` (any 64-bit value).
GeneratedSingleScene generate_single_scene(SingleFamily family, std::uint64_t seed);

}  // namespace slung::scenes
