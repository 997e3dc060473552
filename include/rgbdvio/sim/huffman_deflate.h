#pragma once
/// @file
/// A literal-only deflate encoder (RFC 1950/1951): per block of input, a Huffman code made for
/// that block's byte histogram, and no string matching. That is what zlib's Z_HUFFMAN_ONLY
/// strategy produces too, but zlib spends about 10 ns per byte on it (bookkeeping meant for
/// string matching); a table look-up and a 64-bit bit buffer need under 2. On the simulator's
/// noisy, row-filtered images string matching finds almost nothing, so the output is about
/// as small (docs/simulator.md, bench_sim_render BM_EncodePngFixedFilter).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rgbdvio::sim {

/// Appends to *out a complete zlib stream (header, deflate blocks, Adler-32) that inflates to
/// data[0, size). block_size: input bytes per deflate block (each gets its own code), > 0.
void huffmanOnlyZlib(const uint8_t* data, size_t size, std::vector<uint8_t>* out, size_t block_size = 1 << 16);

/// Lengths of a Huffman code for the frequencies (0 = symbol unused), none longer than
/// max_length. When fewer than two symbols occur, two get length 1, so that the code is
/// complete as inflaters require. Throws InputError when max_length cannot hold the symbols.
std::vector<uint8_t> huffmanCodeLengths(const std::vector<uint64_t>& frequencies, int max_length);

}  // namespace rgbdvio::sim
