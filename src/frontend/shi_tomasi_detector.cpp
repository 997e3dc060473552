// Shi-Tomasi corners with the response computed on the mask's active tiles (see shi_tomasi_detector.h).
#include <rgbdvio/error.h>
#include <rgbdvio/frontend/shi_tomasi_detector.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace rgbdvio {
namespace {

void require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw ConfigError("ShiTomasiOptions." + field + ": expected " + expected);
}

/// out[x] = in[x] + … + in[x + block − 1], x < n.
void sumAlongRow(const int32_t* in, int block, int n, int32_t* out) {
  if (block == 3) {  // the front end's block: a fixed-length sum the compiler vectorizes
    for (int x = 0; x < n; ++x) out[x] = in[x] + in[x + 1] + in[x + 2];
    return;
  }
  for (int x = 0; x < n; ++x) out[x] = in[x];
  for (int k = 1; k < block; ++k) {
    for (int x = 0; x < n; ++x) out[x] += in[x + k];
  }
}

/// The 3×3 Sobel gradients' products at n pixels of a row, from the rows above and below;
/// pixel x reads columns x … x + 2. Restrict-qualified, so that the loop vectorizes; the
/// gradients (|g| ≤ 1020) are 16-bit, whose widening products SSE2 has (32-bit ones it lacks).
void gradientProducts(const uchar* __restrict up, const uchar* __restrict mid, const uchar* __restrict down, int n,
                      int32_t* __restrict pxx, int32_t* __restrict pxy, int32_t* __restrict pyy) {
  for (int x = 0; x < n; ++x) {
    const auto gx = static_cast<int16_t>((up[x + 2] - up[x]) + 2 * (mid[x + 2] - mid[x]) + (down[x + 2] - down[x]));
    const auto gy =
        static_cast<int16_t>((down[x] + 2 * down[x + 1] + down[x + 2]) - (up[x] + 2 * up[x + 1] + up[x + 2]));
    pxx[x] = static_cast<int32_t>(gx) * gx;
    pxy[x] = static_cast<int32_t>(gx) * gy;
    pyy[x] = static_cast<int32_t>(gy) * gy;
  }
}

/// Whether `rect` of the CV_8UC1 `mask` has a nonzero pixel; eight at a time, stopping at the first.
bool anyNonZero(const cv::Mat& mask, const cv::Rect& rect) {
  for (int y = rect.y; y < rect.y + rect.height; ++y) {
    const uchar* p = mask.ptr<uchar>(y) + rect.x;
    int x = 0;
    for (; x + 8 <= rect.width; x += 8) {
      uint64_t eight;
      std::memcpy(&eight, p + x, sizeof eight);
      if (eight != 0) return true;
    }
    for (; x < rect.width; ++x) {
      if (p[x] != 0) return true;
    }
  }
  return false;
}

/// Scratch grows to the largest region seen and never shrinks (resize would zero what it adds).
void growTo(std::vector<int32_t>& v, size_t n) {
  if (v.size() < n) v.resize(n);
}

void addRow(const int32_t* __restrict in, int n, int32_t* __restrict acc) {
  for (int x = 0; x < n; ++x) acc[x] += in[x];
}

/// The smaller eigenvalue of [a b; b c] times scale_sq, as det / λ_max: no cancellation on weak
/// corners, unlike (a + c)/2 − √(…). det is exact in double for blocks up to 7 (the block sums
/// are below 2^26, their products below 2^52), and rounded beyond, as OpenCV's floats round it;
/// λ_max, in float, is exact up to its square root for 3×3 blocks (sums below 2^24), the
/// front end's default. λ_max is 0 or at least 1 (integer sums, and b = 0 when
/// a = c = 0), so adding 1e-30 changes no λ_max ≥ 1 and gives 0 for a flat block without a
/// branch (a branch, or std::max, would keep the loop from vectorizing).
void minEigenvalueRow(const int32_t* __restrict sa, const int32_t* __restrict sb, const int32_t* __restrict sc, int n,
                      float scale_sq, float* __restrict out) {
  for (int x = 0; x < n; ++x) {
    const float a = static_cast<float>(sa[x]);
    const float b = static_cast<float>(sb[x]);
    const float c = static_cast<float>(sc[x]);
    const float half_diff = 0.5f * (a - c);
    const float lambda_max = 0.5f * (a + c) + std::sqrt(half_diff * half_diff + b * b);
    const double det = static_cast<double>(sa[x]) * sc[x] - static_cast<double>(sb[x]) * sb[x];
    out[x] = scale_sq * static_cast<float>(det) / (lambda_max + 1e-30f);
  }
}

/// A float ≥ 0's bits, which order as the floats do.
uint32_t orderedBits(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return bits;
}

}  // namespace

ShiTomasiDetector::ShiTomasiDetector(const ShiTomasiOptions& options) : options_(options) {
  require(options.quality_level > 0.0 && options.quality_level <= 1.0, "quality_level", "in (0, 1]");
  require(std::isfinite(options.min_distance_px) && options.min_distance_px >= 0.0, "min_distance_px", ">= 0");
  // Up to 31: the block sums of squared 8-bit Sobel gradients then fit in 32 bits.
  require(options.block_size >= 1 && options.block_size <= 31 && options.block_size % 2 == 1, "block_size",
          "odd, 1..31");
  require(options.tile_px >= 4, "tile_px", ">= 4");
}

// The minimum eigenvalue of the structure tensor on `region` of response_. The 3×3 Sobel
// gradients and their block sums are exact integers here (OpenCV scales the gradients to
// floats first); the response is OpenCV's scale, 1 / (4 · block_size · 255) squared, times
// λ_min, which det / λ_max gives without the cancellation of (a + c)/2 − √(…) on weak corners.
// At the image's edges the gradient reads the image mirrored (BORDER_REFLECT_101) and the
// block sum the gradient products mirrored, as cv::cornerMinEigenVal's Sobel and boxFilter do.
void ShiTomasiDetector::computeResponse(const cv::Mat& grey, const cv::Rect& region) {
  const int w = grey.cols;
  const int h = grey.rows;
  const int rb = options_.block_size / 2;
  // The products on region ± rb; the image on that ± 1 (mirrored where it leaves the image).
  const cv::Rect products_rect(region.x - rb, region.y - rb, region.width + 2 * rb, region.height + 2 * rb);
  const cv::Rect image_rect(0, 0, w, h);
  const cv::Rect wanted(products_rect.x - 1, products_rect.y - 1, products_rect.width + 2, products_rect.height + 2);
  const cv::Rect inside = wanted & image_rect;
  cv::copyMakeBorder(grey(inside), padded_, inside.y - wanted.y, wanted.br().y - inside.br().y, inside.x - wanted.x,
                     wanted.br().x - inside.br().x, cv::BORDER_REFLECT_101);
  const int pw = products_rect.width;
  const int ph = products_rect.height;
  const size_t products = static_cast<size_t>(pw) * static_cast<size_t>(ph);
  for (auto* g : {&gxx_, &gxy_, &gyy_}) growTo(*g, products);
  // Columns and rows of products_rect that lie in the image.
  const int xa = std::max(0, -products_rect.x);
  const int xb = std::min(pw, w - products_rect.x);
  const int ya = std::max(0, -products_rect.y);
  const int yb = std::min(ph, h - products_rect.y);
  for (int yy = ya; yy < yb; ++yy) {
    const uchar* up = padded_.ptr<uchar>(yy);  // padded_ row yy + 1 is products row yy
    const uchar* mid = padded_.ptr<uchar>(yy + 1);
    const uchar* down = padded_.ptr<uchar>(yy + 2);
    int32_t* pxx = &gxx_[static_cast<size_t>(yy) * pw];
    int32_t* pxy = &gxy_[static_cast<size_t>(yy) * pw];
    int32_t* pyy = &gyy_[static_cast<size_t>(yy) * pw];
    // padded_ column xx + 1 is products column xx.
    gradientProducts(up + xa, mid + xa, down + xa, xb - xa, pxx + xa, pxy + xa, pyy + xa);
    // Columns outside the image: their mirror's products (reflect-101 about the edge column).
    for (int xx = 0; xx < xa; ++xx) {
      const int mirror = xa + (xa - xx);
      pxx[xx] = pxx[mirror];
      pxy[xx] = pxy[mirror];
      pyy[xx] = pyy[mirror];
    }
    for (int xx = xb; xx < pw; ++xx) {
      const int mirror = (xb - 1) - (xx - (xb - 1));
      pxx[xx] = pxx[mirror];
      pxy[xx] = pxy[mirror];
      pyy[xx] = pyy[mirror];
    }
  }
  for (auto* g : {&gxx_, &gxy_, &gyy_}) {
    int32_t* data = g->data();
    for (int yy = 0; yy < ya; ++yy) std::copy_n(data + (ya + (ya - yy)) * pw, pw, data + yy * pw);
    for (int yy = yb; yy < ph; ++yy) std::copy_n(data + ((yb - 1) - (yy - (yb - 1))) * pw, pw, data + yy * pw);
  }

  // Block sums: along each row, then down the columns, then λ_min, a row at a time. The loops
  // vectorize (the file is built with -fno-math-errno for the square root).
  const int bw = region.width;
  const int block = options_.block_size;
  const size_t plane = static_cast<size_t>(bw) * static_cast<size_t>(ph);
  growTo(row_sums_, 3 * plane);
  int32_t* hxx = row_sums_.data();
  int32_t* hxy = hxx + plane;
  int32_t* hyy = hxy + plane;
  for (int yy = 0; yy < ph; ++yy) {
    const size_t in = static_cast<size_t>(yy) * pw;
    const size_t out = static_cast<size_t>(yy) * bw;
    sumAlongRow(&gxx_[in], block, bw, hxx + out);
    sumAlongRow(&gxy_[in], block, bw, hxy + out);
    sumAlongRow(&gyy_[in], block, bw, hyy + out);
  }
  growTo(column_sums_, 3 * static_cast<size_t>(bw));
  int32_t* sa = column_sums_.data();
  int32_t* sb = sa + bw;
  int32_t* sc = sb + bw;
  const double scale = 1.0 / (4.0 * block * 255.0);
  const float scale_sq = static_cast<float>(scale * scale);
  for (int y = 0; y < region.height; ++y) {
    const size_t first = static_cast<size_t>(y) * bw;
    std::copy_n(hxx + first, bw, sa);
    std::copy_n(hxy + first, bw, sb);
    std::copy_n(hyy + first, bw, sc);
    for (int k = 1; k < block; ++k) {
      const size_t row = static_cast<size_t>(y + k) * bw;
      addRow(hxx + row, bw, sa);
      addRow(hxy + row, bw, sb);
      addRow(hyy + row, bw, sc);
    }
    minEigenvalueRow(sa, sb, sc, bw, scale_sq, response_.ptr<float>(region.y + y) + region.x);
  }
}

void ShiTomasiDetector::detect(const cv::Mat& grey, const cv::Mat& mask_in, int max_corners,
                               std::vector<cv::Point2f>& corners) {
  corners.clear();
  last_computed_fraction_ = 0.0;
  if (grey.empty() || grey.type() != CV_8UC1) throw InputError("ShiTomasiDetector::detect: image must be CV_8UC1");
  if (!mask_in.empty() && (mask_in.type() != CV_8UC1 || mask_in.size() != grey.size())) {
    throw InputError("ShiTomasiDetector::detect: mask must be CV_8UC1 and the image's size");
  }
  if (max_corners < 0) throw InputError("ShiTomasiDetector::detect: max_corners must be >= 0");
  // Pixel offsets are packed into 32 bits, and the mirrored borders need a few pixels.
  if (grey.cols > 30000 || grey.rows > 30000) {
    throw InputError("ShiTomasiDetector::detect: images above 30000 pixels on a side are not supported");
  }
  if (grey.cols < options_.block_size + 2 || grey.rows < options_.block_size + 2) return;  // no room for a corner
  const cv::Mat* mask = &mask_in;
  if (mask_in.empty()) {
    all_set_mask_.create(grey.size(), CV_8UC1);
    all_set_mask_.setTo(255);
    mask = &all_set_mask_;
  }
  const int w = grey.cols;
  const int h = grey.rows;
  const cv::Rect image_rect(0, 0, w, h);

  // Runs of horizontally adjacent tiles with an unmasked pixel: one response computation per run.
  const int tile = options_.tile_px;
  // A run the same as one in the tile row above extends it instead (an open image is one run).
  runs_.clear();
  size_t row_begin = 0;
  for (int y0 = 0; y0 < h; y0 += tile) {
    const int th = std::min(tile, h - y0);
    row_begin = runs_.size();
    int run_start = -1;
    for (int x0 = 0;; x0 += tile) {
      const bool active = x0 < w && anyNonZero(*mask, cv::Rect(x0, y0, std::min(tile, w - x0), th));
      if (active && run_start < 0) run_start = x0;
      if (!active && run_start >= 0) {
        runs_.emplace_back(run_start, y0, std::min(x0, w) - run_start, th);
        run_start = -1;
      }
      if (x0 >= w) break;
    }
    for (size_t i = row_begin; i < runs_.size(); ++i) {
      for (size_t j = 0; j < row_begin; ++j) {  // the runs ending at y0 are among these
        cv::Rect& above = runs_[j];
        if (above.x == runs_[i].x && above.width == runs_[i].width && above.y + above.height == y0) {
          above.height += th;
          runs_[i].width = 0;  // merged; dropped below
          break;
        }
      }
    }
    const auto merged = std::remove_if(runs_.begin() + static_cast<std::ptrdiff_t>(row_begin), runs_.end(),
                                       [](const cv::Rect& r) { return r.width == 0; });
    runs_.erase(merged, runs_.end());
  }
  if (runs_.empty()) return;

  // The response on each run and a 1-px ring around it (the non-maximum suppression looks one
  // pixel out). Overlapping rings are written twice with the same values.
  const int ring = 1;
  response_.create(h, w, CV_32FC1);
  long computed_pixels = 0;
  double max_response = 0.0;
  for (const cv::Rect& run : runs_) {
    const cv::Rect kept =
        cv::Rect(run.x - ring, run.y - ring, run.width + 2 * ring, run.height + 2 * ring) & image_rect;
    computeResponse(grey, kept);
    computed_pixels += kept.area();
    double run_max = 0.0;
    cv::minMaxLoc(response_(run), nullptr, &run_max, nullptr, nullptr, (*mask)(run));
    max_response = std::max(max_response, run_max);
  }
  last_computed_fraction_ = static_cast<double>(computed_pixels) / static_cast<double>(image_rect.area());

  // Local maxima above the quality threshold, under the mask, off the image's outer pixel row.
  // A pixel is goodFeaturesToTrack's candidate when its thresholded response equals its
  // thresholded 3×3 dilation; above the threshold that is "no neighbour is larger".
  const float threshold = static_cast<float>(max_response * options_.quality_level);
  candidates_.clear();
  for (const cv::Rect& run : runs_) {
    const int ya = std::max(run.y, 1);
    const int yb = std::min(run.y + run.height, h - 1);
    const int xa = std::max(run.x, 1);
    const int xb = std::min(run.x + run.width, w - 1);
    for (int y = ya; y < yb; ++y) {
      const float* up = response_.ptr<float>(y - 1);
      const float* row = response_.ptr<float>(y);
      const float* down = response_.ptr<float>(y + 1);
      const uchar* m = mask->ptr<uchar>(y);
      for (int x = xa; x < xb; ++x) {
        const float v = row[x];
        if (!(v > threshold) || v == 0.0f || m[x] == 0) continue;
        if (v < row[x - 1] || v < row[x + 1] || v < up[x - 1] || v < up[x] || v < up[x + 1] || v < down[x - 1] ||
            v < down[x] || v < down[x + 1]) {
          continue;
        }
        candidates_.push_back((static_cast<uint64_t>(orderedBits(v)) << 32) | static_cast<uint32_t>(y * w + x));
      }
    }
  }
  // Strongest first; equal responses by the later pixel first, as OpenCV's comparator orders
  // equal values by address.
  std::sort(candidates_.begin(), candidates_.end(), [](uint64_t a, uint64_t b) { return a > b; });

  // Greedy minimum distance on a grid of min_distance-sized cells, as goodFeaturesToTrack does.
  const auto pixelOf = [w](uint64_t c) {
    const int offset = static_cast<int>(c & 0xffffffffu);
    return cv::Point(offset % w, offset / w);
  };
  const size_t limit = max_corners > 0 ? static_cast<size_t>(max_corners) : candidates_.size();
  if (options_.min_distance_px < 1.0) {
    for (size_t i = 0; i < candidates_.size() && corners.size() < limit; ++i) {
      const cv::Point p = pixelOf(candidates_[i]);
      corners.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    }
    return;
  }
  const int cell = static_cast<int>(std::lround(options_.min_distance_px));
  const int grid_w = (w + cell - 1) / cell;
  const int grid_h = (h + cell - 1) / cell;
  grid_.resize(static_cast<size_t>(grid_w) * static_cast<size_t>(grid_h));
  for (auto& g : grid_) g.clear();
  const double min_distance_sq = options_.min_distance_px * options_.min_distance_px;
  for (size_t i = 0; i < candidates_.size() && corners.size() < limit; ++i) {
    const cv::Point p = pixelOf(candidates_[i]);
    const int cx = p.x / cell;
    const int cy = p.y / cell;
    bool good = true;
    for (int yy = std::max(cy - 1, 0); yy <= std::min(cy + 1, grid_h - 1) && good; ++yy) {
      for (int xx = std::max(cx - 1, 0); xx <= std::min(cx + 1, grid_w - 1) && good; ++xx) {
        for (const cv::Point2f& q : grid_[static_cast<size_t>(yy * grid_w + xx)]) {
          const float dx = static_cast<float>(p.x) - q.x;
          const float dy = static_cast<float>(p.y) - q.y;
          if (dx * dx + dy * dy < min_distance_sq) {
            good = false;
            break;
          }
        }
      }
    }
    if (!good) continue;
    const cv::Point2f corner(static_cast<float>(p.x), static_cast<float>(p.y));
    grid_[static_cast<size_t>(cy * grid_w + cx)].push_back(corner);
    corners.push_back(corner);
  }
}

}  // namespace rgbdvio
