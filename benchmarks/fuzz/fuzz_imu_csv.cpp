// libFuzzer target: EuRoC IMU csv (readEurocImuCsv).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runImuCsv(rgbdvio::fuzz::inputFile("imu.csv", data, size));
  return 0;
}
