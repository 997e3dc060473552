// libFuzzer target: dataset folders (ASL RGB-D, EuRoC, TUM RGB-D) through openDataset(), read to the end.
// The input layout (first byte: the folder layout, then the index and text files separated by
// lines "----") is described in fuzz_targets.h; the images are fixed small files.
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path base = [] {
    const std::filesystem::path b = rgbdvio::fuzz::scratchDir() / "datasets";
    rgbdvio::fuzz::prepareDatasetFolders(b);
    return b;
  }();
  rgbdvio::fuzz::runDataset(base, data, size);
  return 0;
}
