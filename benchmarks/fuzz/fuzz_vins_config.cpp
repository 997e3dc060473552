// libFuzzer target: the VINS-style OpenCV YAML calibration (loadVinsConfig).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runVinsConfig(rgbdvio::fuzz::inputFile("vins_config.yaml", data, size));
  return 0;
}
