// Textures of the simulator's scene: mip-mapped BGR images (real photographs from a folder, or a
// procedural fallback) sampled bilinearly / trilinearly with wrap-around addressing.
#pragma once

#include <rgbdvio/sim/fast_floor.h>

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rgbdvio::sim {

/// One texture with its mip pyramid. Texel (i, j) of level l covers [i, i+1) × [j, j+1) in that
/// level's texel units and its centre is at (i + 0.5, j + 0.5). Sizes are powers of two, so
/// wrap-around (repeat or mirrored repeat) addressing is a bit mask. Colours are BGR in [0, 255].
class Texture {
 public:
  /// Builds the pyramid from an 8-bit grey or BGR(A) image, resized (INTER_AREA) to the nearest
  /// power-of-two size not above max_size per side. Throws InputError for an empty image.
  static Texture fromImage(const cv::Mat& image, const std::string& name, const std::string& origin,
                           int max_size = 512);

  const std::string& name() const { return name_; }
  /// Where it came from: the file path, or "procedural:<pattern>".
  const std::string& origin() const { return origin_; }
  int width() const { return w_[0]; }
  int height() const { return h_[0]; }
  int levels() const { return static_cast<int>(data_.size()); }
  /// The level-l image as a CV_8UC3 header over the texture's own memory (for tests and tools).
  cv::Mat level(int l) const;

  /// Bilinear sample at (s, t) given in texels of LEVEL 0, read from level l, wrapped.
  Eigen::Vector3f sampleBilinear(float s, float t, int l) const {
    const float scale = 1.0f / static_cast<float>(1 << l);
    const float x = s * scale - 0.5f;
    const float y = t * scale - 0.5f;
    // Casting through int64 keeps negative coordinates correct under the mask (two's complement).
    const int64_t xi = floorToInt(x);
    const int64_t yi = floorToInt(y);
    const float ax = x - static_cast<float>(xi);
    const float ay = y - static_cast<float>(yi);
    const int x0 = wrap(xi, w_[l]);
    const int x1 = wrap(xi + 1, w_[l]);
    const int y0 = wrap(yi, h_[l]);
    const int y1 = wrap(yi + 1, h_[l]);
    const uint8_t* base = data_[l].data();
    const int stride = 3 * w_[l];
    const uint8_t* p00 = base + y0 * stride + 3 * x0;
    const uint8_t* p01 = base + y0 * stride + 3 * x1;
    const uint8_t* p10 = base + y1 * stride + 3 * x0;
    const uint8_t* p11 = base + y1 * stride + 3 * x1;
    const float w00 = (1.0f - ax) * (1.0f - ay);
    const float w01 = ax * (1.0f - ay);
    const float w10 = (1.0f - ax) * ay;
    const float w11 = ax * ay;
    return {w00 * p00[0] + w01 * p01[0] + w10 * p10[0] + w11 * p11[0],
            w00 * p00[1] + w01 * p01[1] + w10 * p10[1] + w11 * p11[1],
            w00 * p00[2] + w01 * p01[2] + w10 * p10[2] + w11 * p11[2]};
  }

  /// Mip-mapped sample: lod = log2 of the pixel footprint in level-0 texels. lod ≤ 0 reads level
  /// 0 only (exactly sampleBilinear(s, t, 0)); above the top level, the top level; between levels
  /// l and l+1, level l up to l + 0.25, level l+1 from l + 0.75, a linear blend in between.
  Eigen::Vector3f sample(float s, float t, float lod) const {
    if (!(lod > 0.0f)) return sampleBilinear(s, t, 0);
    const int top = levels() - 1;
    if (lod >= static_cast<float>(top)) return sampleBilinear(s, t, top);
    const int l0 = static_cast<int>(lod);
    // Blend the two levels over the middle half of the interval only ("brilinear", as GPUs do):
    // still continuous in lod, and half the pixels read one level instead of two.
    const float a = std::min(1.0f, std::max(0.0f, 2.0f * (lod - static_cast<float>(l0)) - 0.5f));
    if (a <= 0.0f) return sampleBilinear(s, t, l0);
    if (a >= 1.0f) return sampleBilinear(s, t, l0 + 1);
    return (1.0f - a) * sampleBilinear(s, t, l0) + a * sampleBilinear(s, t, l0 + 1);
  }

  /// Mean colour of the whole texture (its top mip level).
  Eigen::Vector3f meanColor() const;

  /// Mirrored repeat (…, 0 1 … n−1, n−1 … 1 0, 0 1 …) instead of plain repeat: photographs are
  /// not periodic, and plain repeat would put a straight seam, a false edge, at every tile border.
  void setMirrored(bool mirrored) { mirrored_ = mirrored; }
  bool mirrored() const { return mirrored_; }

 private:
  // Index i wrapped into [0, n), n a power of two.
  int wrap(int64_t i, int n) const {
    if (!mirrored_) return static_cast<int>(i & (n - 1));
    const int m = static_cast<int>(i & (2 * n - 1));
    return m < n ? m : 2 * n - 1 - m;
  }

  bool mirrored_ = false;
  std::string name_;
  std::string origin_;
  std::vector<std::vector<uint8_t>> data_;  // BGR, row-major, one vector per level
  std::vector<int> w_;
  std::vector<int> h_;
};

/// Procedural texture patterns used when a photograph is missing; all rich in corners except
/// `blank` (painted wall with faint low-frequency shading, for feature-poor regions).
enum class ProceduralPattern { value_noise, tiles, blobs, blank };

/// A deterministic procedural texture of size×size (a power of two): multi-scale value noise
/// (octaves of bilinearly interpolated lattice noise), irregular tiles with noisy grout, or
/// noisy blobs, coloured by `base_bgr`.
Texture makeProceduralTexture(ProceduralPattern pattern, const std::string& name, uint64_t seed,
                              const Eigen::Vector3f& base_bgr, int size = 256);

/// A glazed ceramic bowl's texture for ScenePrimitive::Kind::bowl (texel row t = polar angle
/// from the bottom / 180° · size, column = azimuth): `base_bgr` with ±3 % low-frequency
/// shading, and a band of `band_bgr` between the polar angles band_from_deg and band_to_deg
/// (a decorated rim). size: a power of two >= 8; 0 <= band_from_deg <= band_to_deg <= 180.
Texture makeGlazedBowlTexture(const std::string& name, uint64_t seed, const Eigen::Vector3f& base_bgr,
                              const Eigen::Vector3f& band_bgr, double band_from_deg, double band_to_deg,
                              int size = 256);
/// The set of textures a scene uses, looked up by name ("brick", "gravel", ...).
class TextureLibrary {
 public:
  /// The folder the textures are read from: `dir` when non-empty, else $RGBDVIO_TEXTURE_DIR,
  /// else /usr/local/share/rgbdvio/textures (where cmake/fetch_textures.sh installs them).
  static std::string resolveDirectory(const std::string& dir);

  /// Loads each named image (<name>.png or <name>.jpg) from resolveDirectory(dir); a missing
  /// or unreadable one is replaced by a procedural texture (and reported by description()).
  /// `use_photographs = false` forces the procedural fallback for all of them.
  static std::shared_ptr<TextureLibrary> load(const std::string& dir, const std::vector<std::string>& names,
                                              bool use_photographs = true, int max_size = 512);

  /// Adds a texture and returns its index (a texture of the same name is replaced).
  int add(Texture texture);
  /// Index of a texture by name, or -1.
  int find(const std::string& name) const;
  const Texture& at(int index) const { return textures_.at(static_cast<size_t>(index)); }
  int size() const { return static_cast<int>(textures_.size()); }

  /// How many textures are photographs and how many procedural.
  int photographCount() const;
  int proceduralCount() const { return size() - photographCount(); }
  /// One line for a dataset's metadata, e.g. "photographs from /usr/local/share/rgbdvio/textures
  /// (brick, gravel, ...); procedural fallback: none".
  std::string description() const;
  const std::string& directory() const { return directory_; }

 private:
  std::vector<Texture> textures_;
  std::string directory_;
};

}  // namespace rgbdvio::sim
