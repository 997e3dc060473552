#pragma once
/// @file
/// A PNG encoder for the simulator's images. OpenCV 4.6's encoder leaves libpng's adaptive
/// filtering on (it tries all five filters on every row) and has zlib do the Huffman coding,
/// which made PNG encoding cost as much as rendering. One fixed row filter and a literal-only
/// Huffman coder of our own are several times cheaper and compress about as well on rendered
/// images (docs/simulator.md, bench_sim_render BM_EncodePngFixedFilter). The files are
/// ordinary PNGs: any decoder, cv::imread included, reads them.

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace rgbdvio::sim {

/// The PNG row filter (PNG specification, section 9.2), the same on every row.
enum class PngFilter : uint8_t { kNone = 0, kSub = 1, kUp = 2, kAverage = 3, kPaeth = 4 };

/// How the filtered rows are compressed: zlib's deflate (its default strategy or run-length),
/// or literal-only Huffman coding by the project's own coder (sim/huffman_deflate.h, the same
/// kind of stream as zlib's Z_HUFFMAN_ONLY, five times faster).
enum class PngDeflate { kDefault, kHuffmanOnly, kRunLength };

struct PngEncoding {
  int level = 1;  ///< zlib level 0–9 (no effect on kHuffmanOnly)
  PngDeflate deflate = PngDeflate::kDefault;
  PngFilter filter = PngFilter::kSub;
};

/// The fastest encoding that still compresses, for colour and depth alike: the Sub filter and
/// literal-only Huffman coding (measured, see the file note).
PngEncoding fastPngEncoding();

/// Encodes CV_8UC1, CV_8UC3 (BGR, written as RGB) or CV_16UC1 (written big-endian, as PNG
/// requires). Throws InputError for any other type or an empty image.
std::vector<uint8_t> encodePng(const cv::Mat& image, const PngEncoding& encoding);

/// encodePng() into a file; throws DataError naming the file when it cannot be written.
void writePngFile(const std::string& path, const cv::Mat& image, const PngEncoding& encoding);

}  // namespace rgbdvio::sim
