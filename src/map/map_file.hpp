#pragma once
// Shared by the map readers (internal): errors naming the file, and opening a map file.
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>

#include "slung/core/error.hpp"

namespace slung::map::detail {

[[noreturn]] inline void fail(const std::string& path, const std::string& reason) {
  throw InvalidInput("", fmt::format("{}: {}", path, reason));
}

/// The file opened for binary reading; a directory, a device or a pipe (which could be endless)
/// or a missing or unreadable file is an error naming it.
inline std::ifstream open_map_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(path, "is a directory, not a map file");
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) fail(path, "is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the map file (missing or unreadable)");
  return in;
}

}  // namespace slung::map::detail
