#pragma once
// Three tiers of failure (see ../shared/STYLE.md):
//  1. bad input -> throw InvalidInput naming the field (CLI exit code 2);
//  2. algorithm outcomes -> a Status in a result struct, never an exception;
//  3. internal invariants -> SLUNG_ASSERT (compiled out with NDEBUG).
#include <cassert>
#include <stdexcept>
#include <string>

namespace slung {

/// Bad input: malformed file, wrong type, NaN, non-positive mass, start inside an obstacle...
/// `field()` is a dotted key path such as "vehicle.mass" or "obstacles[2].semi_axes".
class InvalidInput : public std::runtime_error {
 public:
  InvalidInput(std::string field, const std::string& reason)
      : std::runtime_error(field.empty() ? reason : field + ": " + reason), field_(std::move(field)), reason_(reason) {}
  const std::string& field() const noexcept { return field_; }
  /// The message without the field.
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string field_, reason_;
};

/// InvalidInput from a file: what() is "source: field: reason", field() stays the dotted key.
class InvalidFileInput final : public InvalidInput {
 public:
  InvalidFileInput(const std::string& source, const std::string& field, const std::string& reason)
      : InvalidInput(field, reason), what_(source + ": " + InvalidInput::what()) {}
  const char* what() const noexcept override { return what_.c_str(); }

 private:
  std::string what_;
};

}  // namespace slung

#define SLUNG_ASSERT(cond) assert(cond)
