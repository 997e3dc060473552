// Where the tests find the real data beside the project (../shared) and scratch space.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace rgbdvio::test {

/// ../shared, or $RGBDVIO_SHARED_DIR when set.
inline std::string sharedDir() {
  const char* env = std::getenv("RGBDVIO_SHARED_DIR");
  return env != nullptr ? std::string(env) : std::string(RGBDVIO_SHARED_DIR);
}

inline std::string sharedPath(const std::string& relative) {
  return sharedDir() + "/" + relative;
}

inline bool sharedAvailable(const std::string& relative) {
  return std::filesystem::exists(sharedPath(relative));
}

/// A fresh scratch folder for one test.
inline std::string scratchDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(RGBDVIO_TEST_TMP_DIR) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

inline void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

}  // namespace rgbdvio::test

/// Skips the current test with a message when a file or folder of ../shared is absent.
#define RGBDVIO_REQUIRE_SHARED(relative)                                                    \
  do {                                                                                      \
    if (!::rgbdvio::test::sharedAvailable(relative)) {                                      \
      GTEST_SKIP() << "real data not found: " << ::rgbdvio::test::sharedPath(relative)      \
                   << " (the ../shared folder beside the project; set RGBDVIO_SHARED_DIR)"; \
    }                                                                                       \
  } while (0)
