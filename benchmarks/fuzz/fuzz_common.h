// The libFuzzer side of the targets: a scratch folder in memory (/dev/shm when it exists)
// owned by this process, and the fuzzer's bytes written to a file there, since the parsers
// under test take paths.
#pragma once

#include "fuzz_targets.h"

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>

namespace rgbdvio::fuzz {

/// This process's scratch folder, created on first use.
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    std::filesystem::path base = "/dev/shm";
    if (!std::filesystem::is_directory(base, ec)) base = std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("rgbdvio-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d, ec);
    std::filesystem::create_directories(d);
    return d;
  }();
  // Removed at a normal exit (-max_total_time, -runs); a crash leaves it for inspection.
  static const struct Cleanup {
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup;
  return dir;
}

/// The fuzzer input written to `name` in the scratch folder; returns the path.
inline std::string inputFile(const char* name, const uint8_t* data, size_t size) {
  const std::filesystem::path p = scratchDir() / name;
  writeBytes(p, data, size);
  return p.string();
}

}  // namespace rgbdvio::fuzz
