#include "slung/core/stats.hpp"

#include <algorithm>

#include "slung/core/metrics.hpp"

namespace slung {

std::optional<SummaryStats> summarize(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  const std::size_t n = v.size();
  SummaryStats s;
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.mean = sum / static_cast<double>(n);
  s.min = v.front();
  s.max = v.back();
  s.count = n;
  return s;
}

nlohmann::json summary_stats(std::vector<double> v) {
  nlohmann::json j = nlohmann::json::object();
  const auto s = summarize(std::move(v));
  if (!s) return j;
  j["median"] = s->median;
  j["mean"] = s->mean;
  j["min"] = s->min;
  j["max"] = s->max;
  j["count"] = s->count;
  return j;
}

}  // namespace slung
