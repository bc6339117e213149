// libFuzzer target: the scenario reader (io::parse_scenario). Properties, beyond "no crash, no
// sanitizer report, no hang": every rejection is InvalidInput naming the source file; an
// accepted scenario's normalized form reads back to the same normalized form.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <string_view>

#include "slung/core/error.hpp"
#include "slung/io/scenario_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json normalized;
  try {
    normalized = slung::io::scenario_to_json(slung::io::parse_scenario(text, "fuzz.yaml"));
  } catch (const slung::InvalidInput& e) {
    if (std::string_view(e.what()).rfind("fuzz.yaml", 0) != 0) {
      std::fprintf(stderr, "rejection without the file name: %s\n", e.what());
      std::abort();
    }
    return 0;
  }
  try {
    const nlohmann::json again =
        slung::io::scenario_to_json(slung::io::parse_scenario(normalized.dump(), "normalized.yaml"));
    if (again != normalized) {
      std::fprintf(stderr, "normalized form changed on reading it back:\n%s\n%s\n", normalized.dump().c_str(),
                   again.dump().c_str());
      std::abort();
    }
  } catch (const slung::InvalidInput& e) {
    std::fprintf(stderr, "normalized form rejected: %s\n%s\n", e.what(), normalized.dump().c_str());
    std::abort();
  }
  return 0;
}
