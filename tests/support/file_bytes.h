// A file's bytes, for tests that compare what was written or read against the file itself.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace skelpipe::testing {

// The whole file; empty when it cannot be read (the comparison that follows then fails).
inline std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace skelpipe::testing
