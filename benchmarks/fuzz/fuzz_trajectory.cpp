// libFuzzer target: trajectory files (readTrajectory, the TUM and VINS csv readers, EuRoC ground truth).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runTrajectory(rgbdvio::fuzz::inputFile("trajectory.txt", data, size));
  return 0;
}
