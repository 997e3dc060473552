// libFuzzer target: estimator options YAML (loadEstimatorOptions, then validate()).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runEstimatorOptions(rgbdvio::fuzz::inputFile("options.yaml", data, size));
  return 0;
}
