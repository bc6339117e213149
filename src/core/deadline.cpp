#include "slung/core/deadline.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace slung {
namespace {

using Rep = DeadlineClock::rep;
constexpr Rep kUnset = std::numeric_limits<Rep>::max();
std::atomic<Rep> g_deadline{kUnset};
std::atomic<double> g_limit{0.0};

}  // namespace

void set_command_time_limit(double seconds) {
  if (!(seconds > 0.0) || !std::isfinite(seconds)) {
    clear_command_deadline();
    return;
  }
  const auto d = std::chrono::duration_cast<DeadlineClock::duration>(std::chrono::duration<double>(seconds));
  g_limit.store(seconds, std::memory_order_relaxed);
  g_deadline.store((DeadlineClock::now() + d).time_since_epoch().count(), std::memory_order_relaxed);
}

void clear_command_deadline() {
  g_deadline.store(kUnset, std::memory_order_relaxed);
  g_limit.store(0.0, std::memory_order_relaxed);
}

DeadlineClock::time_point command_deadline() {
  const Rep r = g_deadline.load(std::memory_order_relaxed);
  if (r == kUnset) return DeadlineClock::time_point::max();
  return DeadlineClock::time_point(DeadlineClock::duration(r));
}

bool command_deadline_passed() {
  const Rep r = g_deadline.load(std::memory_order_relaxed);
  return r != kUnset && DeadlineClock::now().time_since_epoch().count() > r;
}

double command_time_left() {
  const Rep r = g_deadline.load(std::memory_order_relaxed);
  if (r == kUnset) return std::numeric_limits<double>::infinity();
  const auto left = DeadlineClock::duration(r) - DeadlineClock::now().time_since_epoch();
  return std::max(0.0, std::chrono::duration<double>(left).count());
}

double command_time_limit() { return g_limit.load(std::memory_order_relaxed); }

}  // namespace slung
