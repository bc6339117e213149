// Checks on a scenario's physical sections that several modules share.
#include "slung/core/scenario.hpp"

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung {

void check_delay_step(double delay, double dt, std::string_view dt_key) {
  if (!(delay >= kMinDelayPerStep * dt)) {
    throw InvalidInput(kAttitudeDelayKey,
                       fmt::format("must be >= {} x {} ({} s: RK4 on the Pade pole -2/delay is unstable below that), "
                                   "got {} s",
                                   kMinDelayPerStep, dt_key, dt, delay));
  }
}

}  // namespace slung
