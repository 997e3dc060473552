// libFuzzer target: fault plan specs (parseFaultPlan), described when they parse.
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rgbdvio::fuzz::runFaultPlan(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
