#pragma once
// Wall time of the pipeline stages (the `stages_ms` of results and benchmarks).
#include <chrono>

namespace slung {

/// Milliseconds from t0 to now (steady clock).
inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace slung
