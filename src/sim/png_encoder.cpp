#include <rgbdvio/sim/png_encoder.h>

#include <rgbdvio/error.h>
#include <rgbdvio/sim/huffman_deflate.h>

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>

namespace rgbdvio::sim {
namespace {

void putU32(std::vector<uint8_t>* out, uint32_t v) {
  out->push_back(static_cast<uint8_t>(v >> 24));
  out->push_back(static_cast<uint8_t>(v >> 16));
  out->push_back(static_cast<uint8_t>(v >> 8));
  out->push_back(static_cast<uint8_t>(v));
}

// Appends one chunk: length, type, data, CRC over type and data.
void putChunk(std::vector<uint8_t>* out, const char type[4], const uint8_t* data, size_t size) {
  putU32(out, static_cast<uint32_t>(size));
  const size_t type_at = out->size();
  out->insert(out->end(), type, type + 4);
  out->insert(out->end(), data, data + size);
  const uLong crc = crc32(0L, out->data() + type_at, static_cast<uInt>(size + 4));
  putU32(out, static_cast<uint32_t>(crc));
}

uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a);
  const int pb = std::abs(p - b);
  const int pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return static_cast<uint8_t>(a);
  return static_cast<uint8_t>(pb <= pc ? b : c);
}

// The image's row in PNG byte order: RGB instead of BGR, 16-bit samples big-endian.
void rawRow(const cv::Mat& image, int r, uint8_t* out) {
  const int n = image.cols;
  if (image.type() == CV_8UC3) {
    const uint8_t* p = image.ptr<uint8_t>(r);
    for (int c = 0; c < n; ++c, p += 3, out += 3) {
      out[0] = p[2];
      out[1] = p[1];
      out[2] = p[0];
    }
  } else if (image.type() == CV_16UC1) {
    const uint16_t* p = image.ptr<uint16_t>(r);
    for (int c = 0; c < n; ++c, out += 2) {
      out[0] = static_cast<uint8_t>(p[c] >> 8);
      out[1] = static_cast<uint8_t>(p[c]);
    }
  } else {
    const uint8_t* p = image.ptr<uint8_t>(r);
    std::copy(p, p + n, out);
  }
}

// Writes the filter byte and the filtered row; prior is the previous raw row (zeros above row 0).
void filterRow(PngFilter filter, const uint8_t* row, const uint8_t* prior, size_t len, size_t bpp, uint8_t* out) {
  out[0] = static_cast<uint8_t>(filter);
  uint8_t* f = out + 1;
  switch (filter) {
    case PngFilter::kNone:
      std::copy(row, row + len, f);
      break;
    case PngFilter::kSub:
      for (size_t i = 0; i < bpp; ++i) f[i] = row[i];
      for (size_t i = bpp; i < len; ++i) f[i] = static_cast<uint8_t>(row[i] - row[i - bpp]);
      break;
    case PngFilter::kUp:
      for (size_t i = 0; i < len; ++i) f[i] = static_cast<uint8_t>(row[i] - prior[i]);
      break;
    case PngFilter::kAverage:
      for (size_t i = 0; i < bpp; ++i) f[i] = static_cast<uint8_t>(row[i] - (prior[i] >> 1));
      for (size_t i = bpp; i < len; ++i) f[i] = static_cast<uint8_t>(row[i] - ((row[i - bpp] + prior[i]) >> 1));
      break;
    case PngFilter::kPaeth:
      for (size_t i = 0; i < bpp; ++i) f[i] = static_cast<uint8_t>(row[i] - prior[i]);
      for (size_t i = bpp; i < len; ++i) {
        f[i] = static_cast<uint8_t>(row[i] - paeth(row[i - bpp], prior[i], prior[i - bpp]));
      }
      break;
  }
}

}  // namespace

PngEncoding fastPngEncoding() { return {1, PngDeflate::kHuffmanOnly, PngFilter::kSub}; }

std::vector<uint8_t> encodePng(const cv::Mat& image, const PngEncoding& enc) {
  const int type = image.type();
  if (image.empty() || (type != CV_8UC1 && type != CV_8UC3 && type != CV_16UC1)) {
    throw InputError("encodePng: the image must be a non-empty CV_8UC1, CV_8UC3 or CV_16UC1 matrix");
  }
  if (enc.level < 0 || enc.level > 9) throw InputError("encodePng: the zlib level must lie in 0..9");
  const size_t bpp = type == CV_8UC3 ? 3 : (type == CV_16UC1 ? 2 : 1);
  const size_t row_bytes = bpp * static_cast<size_t>(image.cols);
  const size_t rows = static_cast<size_t>(image.rows);

  // All rows filtered into one buffer, then one deflate call: faster than row by row, and a
  // frame is only ~1 MB.
  std::vector<uint8_t> filtered((row_bytes + 1) * rows);
  std::vector<uint8_t> prior(row_bytes, 0), row(row_bytes);
  for (size_t r = 0; r < rows; ++r) {
    rawRow(image, static_cast<int>(r), row.data());
    filterRow(enc.filter, row.data(), prior.data(), row_bytes, bpp, filtered.data() + r * (row_bytes + 1));
    prior.swap(row);
  }

  std::vector<uint8_t> idat;
  if (enc.deflate == PngDeflate::kHuffmanOnly) {
    idat.reserve(filtered.size() / 2);
    huffmanOnlyZlib(filtered.data(), filtered.size(), &idat);
  } else {
    z_stream zs{};
    const int strategy = enc.deflate == PngDeflate::kRunLength ? Z_RLE : Z_DEFAULT_STRATEGY;
    if (deflateInit2(&zs, enc.level, Z_DEFLATED, 15, 8, strategy) != Z_OK) {
      throw InputError("encodePng: zlib refused to initialize");
    }
    std::unique_ptr<z_stream, int (*)(z_stream*)> guard(&zs, deflateEnd);
    idat.resize(deflateBound(&zs, static_cast<uLong>(filtered.size())));
    zs.next_in = filtered.data();
    zs.avail_in = static_cast<uInt>(filtered.size());
    zs.next_out = idat.data();
    zs.avail_out = static_cast<uInt>(idat.size());
    if (deflate(&zs, Z_FINISH) != Z_STREAM_END) throw InputError("encodePng: zlib failed to compress the image");
    idat.resize(zs.total_out);
  }

  std::vector<uint8_t> png;
  png.reserve(idat.size() + 64);
  const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.insert(png.end(), signature, signature + 8);
  std::vector<uint8_t> ihdr;
  putU32(&ihdr, static_cast<uint32_t>(image.cols));
  putU32(&ihdr, static_cast<uint32_t>(image.rows));
  ihdr.push_back(type == CV_16UC1 ? 16 : 8);  // bit depth
  ihdr.push_back(type == CV_8UC3 ? 2 : 0);    // colour type: truecolour or greyscale
  ihdr.push_back(0);                          // deflate
  ihdr.push_back(0);                          // adaptive filtering (method 0)
  ihdr.push_back(0);                          // no interlace
  putChunk(&png, "IHDR", ihdr.data(), ihdr.size());
  putChunk(&png, "IDAT", idat.data(), idat.size());
  putChunk(&png, "IEND", nullptr, 0);
  return png;
}

void writePngFile(const std::string& path, const cv::Mat& image, const PngEncoding& encoding) {
  const std::vector<uint8_t> png = encodePng(image, encoding);
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), std::fclose);
  if (!f) throw DataError(path + ": cannot open for writing");
  if (std::fwrite(png.data(), 1, png.size(), f.get()) != png.size()) throw DataError(path + ": write failed");
  if (std::fclose(f.release()) != 0) throw DataError(path + ": write failed");
}

}  // namespace rgbdvio::sim
