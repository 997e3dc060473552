// The literal-only deflate coder behind the simulator's PNGs: zlib inflates its streams back to
// the input (one block and many, empty input, a single repeated byte), and its code lengths are
// complete prefix codes within the length limit even for histograms whose plain Huffman code
// would be deeper.
#include <rgbdvio/error.h>
#include <rgbdvio/sim/huffman_deflate.h>

#include <gtest/gtest.h>

#include <zlib.h>

#include <random>
#include <vector>

namespace {

using rgbdvio::sim::huffmanCodeLengths;
using rgbdvio::sim::huffmanOnlyZlib;

std::vector<uint8_t> inflateAll(const std::vector<uint8_t>& stream, size_t expected_size) {
  std::vector<uint8_t> out(expected_size + 16);
  uLongf out_size = static_cast<uLongf>(out.size());
  const int rc = uncompress(out.data(), &out_size, stream.data(), static_cast<uLong>(stream.size()));
  EXPECT_EQ(rc, Z_OK) << "zlib could not inflate the stream";
  out.resize(rc == Z_OK ? out_size : 0);
  return out;
}

// Σ 2^-length over the used symbols, times 2^max_length: equal to 2^max_length for a complete code.
uint64_t kraftSum(const std::vector<uint8_t>& lengths, int max_length) {
  uint64_t sum = 0;
  for (const uint8_t l : lengths) {
    if (l > 0) sum += uint64_t{1} << (max_length - l);
  }
  return sum;
}

TEST(HuffmanDeflate, ZlibInflatesTheStreamToTheInput) {
  std::mt19937 rng(3);
  std::vector<uint8_t> data(200000);
  // Skewed like a filtered image: mostly small residuals around 0, some uniform noise.
  std::normal_distribution<double> residual(0.0, 4.0);
  for (size_t i = 0; i < data.size(); ++i) {
    data[i] = i % 7 == 0 ? static_cast<uint8_t>(rng()) : static_cast<uint8_t>(static_cast<int>(residual(rng)));
  }
  for (const size_t block : {size_t{1} << 16, size_t{1000}, data.size() * 2}) {
    std::vector<uint8_t> stream;
    huffmanOnlyZlib(data.data(), data.size(), &stream, block);
    EXPECT_EQ(inflateAll(stream, data.size()), data) << "block size " << block;
    EXPECT_LT(stream.size(), data.size()) << "a skewed histogram must compress";
  }
}

TEST(HuffmanDeflate, HandlesEmptyAndSingleValuedInput) {
  std::vector<uint8_t> stream;
  huffmanOnlyZlib(nullptr, 0, &stream);
  EXPECT_TRUE(inflateAll(stream, 0).empty());
  const std::vector<uint8_t> same(5000, 0xab);
  stream.clear();
  huffmanOnlyZlib(same.data(), same.size(), &stream);
  EXPECT_EQ(inflateAll(stream, same.size()), same);
  EXPECT_LT(stream.size(), same.size() / 4);  // one bit per byte
}

TEST(HuffmanDeflate, LimitsCodeLengthsAndKeepsTheCodeComplete) {
  // Fibonacci frequencies make the plain Huffman tree a chain, 29 deep for 30 symbols.
  std::vector<uint64_t> freq(40, 0);
  uint64_t a = 1, b = 1;
  for (int s = 0; s < 30; ++s) {
    freq[s] = a;
    const uint64_t c = a + b;
    a = b, b = c;
  }
  for (const int limit : {7, 15}) {
    const std::vector<uint8_t> lengths = huffmanCodeLengths(freq, limit);
    ASSERT_EQ(lengths.size(), freq.size());
    for (size_t s = 0; s < freq.size(); ++s) {
      EXPECT_EQ(lengths[s] > 0, freq[s] > 0) << "symbol " << s;
      EXPECT_LE(lengths[s], limit) << "symbol " << s;
    }
    EXPECT_EQ(kraftSum(lengths, limit), uint64_t{1} << limit) << "limit " << limit;
    EXPECT_LE(lengths[29], lengths[0]) << "the most frequent symbol must not get a longer code";
  }
  // One used symbol: a stand-in makes two codes of one bit.
  std::vector<uint64_t> one(5, 0);
  one[3] = 9;
  const std::vector<uint8_t> l1 = huffmanCodeLengths(one, 15);
  EXPECT_EQ(l1[3], 1);
  EXPECT_EQ(kraftSum(l1, 15), uint64_t{1} << 15);
  EXPECT_THROW(huffmanCodeLengths(std::vector<uint64_t>(300, 1), 8), rgbdvio::InputError);
}

}  // namespace
