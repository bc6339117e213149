#pragma once
// Helpers shared by the test executables (tests/unit/<module>/ and tests/regression/; the
// test targets have tests/ on their include path). SLUNG_SOURCE_DIR is the source tree.
#include <string>
#include <variant>

#include "slung/core/metrics.hpp"
#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/io/scenario_io.hpp"

namespace slung::test_support {

/// The shipped example examples/<name> (".yaml" appended when the name has no extension).
inline Scenario example(std::string name) {
  if (name.size() < 5 || name.compare(name.size() - 5, 5, ".yaml") != 0) name += ".yaml";
  return io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/examples/" + name);
}

/// A vertical cylinder of radius r at (x, y), unbounded in z.
inline Obstacle cylinder(double x, double y, double r) {
  Obstacle o;
  o.shape = Obstacle::Shape::Cylinder;
  o.center = Vec3(x, y, 0);
  o.radius = r;
  return o;
}

/// A team flight's metrics (throws std::bad_variant_access when the result holds a failed plan's).
inline const TeamSimMetrics& flown(const Result& r) { return std::get<TeamSimMetrics>(r.metrics); }

}  // namespace slung::test_support
