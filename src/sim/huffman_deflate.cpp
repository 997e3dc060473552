#include <rgbdvio/sim/huffman_deflate.h>

#include <rgbdvio/error.h>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <string>

namespace rgbdvio::sim {
namespace {

// Deflate writes its fields least-significant bit first; Huffman codes go most-significant bit
// first, so they are stored here bit-reversed.
class BitWriter {
 public:
  explicit BitWriter(std::vector<uint8_t>* out) : out_(out) {}
  void put(uint32_t bits, int count) {
    buffer_ |= static_cast<uint64_t>(bits) << filled_;
    filled_ += count;
    if (filled_ >= 32) {
      const auto word = static_cast<uint32_t>(buffer_);
      const uint8_t bytes[4] = {static_cast<uint8_t>(word), static_cast<uint8_t>(word >> 8),
                                static_cast<uint8_t>(word >> 16), static_cast<uint8_t>(word >> 24)};
      out_->insert(out_->end(), bytes, bytes + 4);
      buffer_ >>= 32;
      filled_ -= 32;
    }
  }
  /// Pads the last byte with zero bits.
  void flush() {
    while (filled_ > 0) {
      out_->push_back(static_cast<uint8_t>(buffer_));
      buffer_ >>= 8;
      filled_ = std::max(0, filled_ - 8);
    }
    buffer_ = 0;
  }

 private:
  std::vector<uint8_t>* out_;
  uint64_t buffer_ = 0;
  int filled_ = 0;  // < 32 between calls
};

uint32_t reverseBits(uint32_t code, int length) {
  uint32_t r = 0;
  for (int i = 0; i < length; ++i, code >>= 1) r = (r << 1) | (code & 1u);
  return r;
}

// Canonical codes (RFC 1951, 3.2.2) from the lengths, bit-reversed for the BitWriter.
std::vector<uint32_t> canonicalCodes(const std::vector<uint8_t>& lengths) {
  std::array<uint32_t, 16> count{}, next{};
  for (const uint8_t l : lengths) ++count[l];
  count[0] = 0;
  uint32_t code = 0;
  for (int bits = 1; bits < 16; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  std::vector<uint32_t> codes(lengths.size(), 0);
  for (size_t s = 0; s < lengths.size(); ++s) {
    if (lengths[s] != 0) codes[s] = reverseBits(next[lengths[s]]++, lengths[s]);
  }
  return codes;
}

// Unlimited Huffman code lengths (two-queue construction over the sorted leaves).
std::vector<uint8_t> plainHuffmanLengths(const std::vector<uint64_t>& freq) {
  struct Node {
    uint64_t weight;
    int parent;
  };
  std::vector<int> symbols;
  for (size_t s = 0; s < freq.size(); ++s) {
    if (freq[s] > 0) symbols.push_back(static_cast<int>(s));
  }
  std::stable_sort(symbols.begin(), symbols.end(), [&](int a, int b) { return freq[a] < freq[b]; });
  const size_t leaves = symbols.size();
  std::vector<Node> nodes;
  nodes.reserve(2 * leaves);
  for (const int s : symbols) nodes.push_back({freq[s], -1});
  // Leaves in [leaf, leaves) and internal nodes in [inner, nodes.size()) are both in weight order.
  size_t leaf = 0, inner = leaves;
  const auto takeLightest = [&]() {
    const bool use_leaf = leaf < leaves && (inner >= nodes.size() || nodes[leaf].weight <= nodes[inner].weight);
    return static_cast<int>(use_leaf ? leaf++ : inner++);
  };
  for (size_t merges = 1; merges < leaves; ++merges) {
    const int a = takeLightest();
    const int b = takeLightest();
    nodes.push_back({nodes[a].weight + nodes[b].weight, -1});
    nodes[a].parent = nodes[b].parent = static_cast<int>(nodes.size() - 1);
  }
  std::vector<int> depth(nodes.size(), 0);
  for (int i = static_cast<int>(nodes.size()) - 2; i >= 0; --i) depth[i] = depth[nodes[i].parent] + 1;
  std::vector<uint8_t> lengths(freq.size(), 0);
  for (size_t i = 0; i < leaves; ++i) lengths[symbols[i]] = static_cast<uint8_t>(std::min(depth[i], 255));
  return lengths;
}

// The code-length alphabet's order in the block header (RFC 1951, 3.2.7).
constexpr int kCodeLengthOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

void writeBlock(const uint8_t* data, size_t size, bool last, BitWriter* bits) {
  // Literal/length alphabet: bytes 0..255 and end-of-block 256; no length codes are used.
  std::vector<uint64_t> freq(257, 0);
  for (size_t i = 0; i < size; ++i) ++freq[data[i]];
  freq[256] = 1;
  const std::vector<uint8_t> lit_len = huffmanCodeLengths(freq, 15);
  const std::vector<uint32_t> lit_code = canonicalCodes(lit_len);

  // The 257 literal/length code lengths and one distance code length (0: no distances), sent
  // with the code-length code; runs of equal lengths use symbols 16 (repeat the previous 3–6
  // times), 17 and 18 (3–10 and 11–138 zeros).
  std::vector<uint8_t> all(lit_len);
  all.push_back(0);
  struct Run {
    int symbol, extra, extra_bits;
  };
  std::vector<Run> runs;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j] == all[i]) ++j;
    size_t n = j - i;
    if (all[i] == 0) {
      while (n >= 11) {
        const size_t k = std::min<size_t>(n, 138);
        runs.push_back({18, static_cast<int>(k - 11), 7});
        n -= k;
      }
      if (n >= 3) runs.push_back({17, static_cast<int>(n - 3), 3}), n = 0;
      for (; n > 0; --n) runs.push_back({0, 0, 0});
    } else {
      runs.push_back({all[i], 0, 0});
      --n;
      while (n >= 3) {
        const size_t k = std::min<size_t>(n, 6);
        runs.push_back({16, static_cast<int>(k - 3), 2});
        n -= k;
      }
      for (; n > 0; --n) runs.push_back({all[i], 0, 0});
    }
    i = j;
  }
  std::vector<uint64_t> cl_freq(19, 0);
  for (const Run& r : runs) ++cl_freq[r.symbol];
  const std::vector<uint8_t> cl_len = huffmanCodeLengths(cl_freq, 7);
  const std::vector<uint32_t> cl_code = canonicalCodes(cl_len);
  int hclen = 19;
  while (hclen > 4 && cl_len[kCodeLengthOrder[hclen - 1]] == 0) --hclen;

  bits->put(last ? 1u : 0u, 1);
  bits->put(2u, 2);                   // dynamic Huffman codes
  bits->put(257u - 257u, 5);          // HLIT: 257 literal/length codes
  bits->put(0u, 5);                   // HDIST: 1 distance code
  bits->put(static_cast<uint32_t>(hclen - 4), 4);
  for (int i = 0; i < hclen; ++i) bits->put(cl_len[kCodeLengthOrder[i]], 3);
  for (const Run& r : runs) {
    bits->put(cl_code[r.symbol], cl_len[r.symbol]);
    if (r.extra_bits > 0) bits->put(static_cast<uint32_t>(r.extra), r.extra_bits);
  }
  for (size_t i = 0; i < size; ++i) bits->put(lit_code[data[i]], lit_len[data[i]]);
  bits->put(lit_code[256], lit_len[256]);
}

}  // namespace

std::vector<uint8_t> huffmanCodeLengths(const std::vector<uint64_t>& frequencies, int max_length) {
  std::vector<uint64_t> freq = frequencies;
  size_t used = 0;
  for (const uint64_t f : freq) used += f > 0 ? 1 : 0;
  if (max_length < 1 || max_length > 31 || (max_length < 31 && used > (size_t{1} << max_length))) {
    throw InputError("huffmanCodeLengths: " + std::to_string(used) + " symbols do not fit codes of at most " +
                     std::to_string(max_length) + " bits");
  }
  if (freq.size() < 2) throw InputError("huffmanCodeLengths: an alphabet needs at least two symbols");
  // Fewer than two symbols in use: add stand-ins with frequency 1 so the code is complete.
  for (size_t s = 0; used < 2 && s < freq.size(); ++s) {
    if (freq[s] == 0) freq[s] = 1, ++used;
  }
  // Too long: flatten the histogram (halve every count, keeping each at least 1) until the
  // tree is shallow enough. The result is still a Huffman code, hence complete.
  for (;;) {
    std::vector<uint8_t> lengths = plainHuffmanLengths(freq);
    if (*std::max_element(lengths.begin(), lengths.end()) <= max_length) return lengths;
    for (uint64_t& f : freq) {
      if (f > 0) f = std::max<uint64_t>(1, f >> 1);
    }
  }
}

void huffmanOnlyZlib(const uint8_t* data, size_t size, std::vector<uint8_t>* out, size_t block_size) {
  if (block_size == 0) throw InputError("huffmanOnlyZlib: block_size must be positive");
  out->push_back(0x78);  // deflate, 32 KB window
  out->push_back(0x01);  // fastest compression; (0x78 · 256 + 0x01) % 31 == 0
  BitWriter bits(out);
  size_t at = 0;
  do {
    const size_t n = std::min(block_size, size - at);
    writeBlock(data + at, n, at + n == size, &bits);
    at += n;
  } while (at < size);
  bits.flush();
  const uLong adler = adler32(adler32(0L, Z_NULL, 0), data, static_cast<uInt>(size));
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<uint8_t>(adler >> shift));
}

}  // namespace rgbdvio::sim
