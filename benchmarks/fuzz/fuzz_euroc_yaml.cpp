// libFuzzer target: EuRoC sensor.yaml, read as a camera and as an IMU file (loadEurocCameraYaml, loadEurocImuYaml).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runEurocYaml(rgbdvio::fuzz::inputFile("sensor.yaml", data, size));
  return 0;
}
