#pragma once
// Self-contained HTML viewer for `slung-result/1` files (docs/viewer.md).
#include <string>

#include <nlohmann/json.hpp>

namespace slung::view {

/// True when the viewer bundle was built into this library (SLUNG_BUILD_VIEWER with npm).
bool viewer_available();

/// One HTML page with all code and the result data inlined; opens from disk with no network.
/// Throws std::runtime_error when the viewer is not available.
std::string render_view_html(const nlohmann::json& result);

}  // namespace slung::view
