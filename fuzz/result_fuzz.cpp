// libFuzzer target: the result reader (io::parse_result, what `slung view` runs). Properties:
// no crash, no sanitizer report, no hang; every rejection is InvalidInput naming the source; an
// accepted result written back as text (rounded, as the writer does) is accepted again.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "slung/core/error.hpp"
#include "slung/io/result_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  try {
    j = slung::io::parse_result(text, "fuzz.json");
  } catch (const slung::InvalidInput& e) {
    if (std::string_view(e.what()).rfind("fuzz.json", 0) != 0) {
      std::fprintf(stderr, "rejection without the file name: %s\n", e.what());
      std::abort();
    }
    return 0;
  }
  try {
    slung::io::parse_result(j.dump(), "again.json");
  } catch (const slung::InvalidInput& e) {
    std::fprintf(stderr, "accepted result rejected after a round trip: %s\n", e.what());
    std::abort();
  }
  return 0;
}
