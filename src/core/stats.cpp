#include "slung/core/stats.hpp"

#include <algorithm>

namespace slung {

nlohmann::json summary_stats(std::vector<double> v) {
  nlohmann::json j = nlohmann::json::object();
  if (v.empty()) return j;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  const std::size_t n = v.size();
  j["median"] = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  j["mean"] = sum / static_cast<double>(n);
  j["min"] = v.front();
  j["max"] = v.back();
  j["count"] = n;
  return j;
}

}  // namespace slung
