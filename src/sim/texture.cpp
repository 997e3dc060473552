// Texture pyramids, procedural fallback patterns and the texture library of the simulator.
#include <rgbdvio/error.h>
#include <rgbdvio/sim/texture.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace rgbdvio::sim {
namespace {

int floorPowerOfTwo(int v) {
  int p = 1;
  while (p * 2 <= v) p *= 2;
  return p;
}

// SplitMix64: a tiny, well-mixed hash used to make lattice values from integer coordinates.
uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double latticeValue(uint64_t seed, int64_t i, int64_t j) {
  const uint64_t h = mix64(seed ^ mix64(static_cast<uint64_t>(i) * 0x632be59bd9b4e019ULL + static_cast<uint64_t>(j)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
}

// Periodic value noise on a lattice of `period` cells over the texture, smoothstep-interpolated.
double valueNoise(uint64_t seed, double x, double y, int period) {
  const double xf = std::floor(x);
  const double yf = std::floor(y);
  const double ax = x - xf;
  const double ay = y - yf;
  const double sx = ax * ax * (3.0 - 2.0 * ax);
  const double sy = ay * ay * (3.0 - 2.0 * ay);
  const auto wrap = [period](int64_t v) { return ((v % period) + period) % period; };
  const int64_t x0 = wrap(static_cast<int64_t>(xf));
  const int64_t y0 = wrap(static_cast<int64_t>(yf));
  const int64_t x1 = wrap(x0 + 1);
  const int64_t y1 = wrap(y0 + 1);
  const double v00 = latticeValue(seed, x0, y0);
  const double v01 = latticeValue(seed, x1, y0);
  const double v10 = latticeValue(seed, x0, y1);
  const double v11 = latticeValue(seed, x1, y1);
  return (1 - sy) * ((1 - sx) * v00 + sx * v01) + sy * ((1 - sx) * v10 + sx * v11);
}

// Octaves of value noise from 4 lattice cells across the texture up to 2-texel cells: a
// fractal, corner-rich pattern in [0, 1].
double fractalNoise(uint64_t seed, int size, int px, int py, int first_period, double persistence) {
  double sum = 0.0;
  double norm = 0.0;
  double amp = 1.0;
  for (int period = first_period; period <= size / 2; period *= 2) {
    const double cell = static_cast<double>(size) / period;
    sum += amp * valueNoise(seed + static_cast<uint64_t>(period), (px + 0.5) / cell, (py + 0.5) / cell, period);
    norm += amp;
    amp *= persistence;
  }
  return sum / norm;
}

}  // namespace

Texture Texture::fromImage(const cv::Mat& image, const std::string& name, const std::string& origin, int max_size) {
  if (image.empty()) throw InputError("Texture::fromImage: empty image for texture '" + name + "'");
  if (image.depth() != CV_8U) throw InputError("Texture::fromImage: texture '" + name + "' must be 8-bit");
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else if (image.channels() == 3) {
    bgr = image;
  } else {
    throw InputError("Texture::fromImage: texture '" + name + "' has " + std::to_string(image.channels()) +
                     " channels, expected 1, 3 or 4");
  }
  const int w = std::max(1, floorPowerOfTwo(std::min(bgr.cols, max_size)));
  const int h = std::max(1, floorPowerOfTwo(std::min(bgr.rows, max_size)));
  cv::Mat level;
  if (w != bgr.cols || h != bgr.rows) {
    cv::resize(bgr, level, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  } else {
    level = bgr.clone();
  }
  Texture t;
  t.name_ = name;
  t.origin_ = origin;
  // Box-filtered (2×2 average) pyramid down to one texel per side.
  while (true) {
    const cv::Mat c = level.isContinuous() ? level : level.clone();
    t.data_.emplace_back(c.data, c.data + static_cast<size_t>(c.total()) * 3);
    t.w_.push_back(c.cols);
    t.h_.push_back(c.rows);
    if (c.cols == 1 && c.rows == 1) break;
    cv::Mat next;
    cv::resize(c, next, cv::Size(std::max(1, c.cols / 2), std::max(1, c.rows / 2)), 0, 0, cv::INTER_AREA);
    level = next;
  }
  return t;
}

cv::Mat Texture::level(int l) const {
  const auto i = static_cast<size_t>(l);
  return cv::Mat(h_.at(i), w_.at(i), CV_8UC3, const_cast<uint8_t*>(data_.at(i).data()));
}

Eigen::Vector3f Texture::meanColor() const {
  const std::vector<uint8_t>& top = data_.back();
  return {static_cast<float>(top[0]), static_cast<float>(top[1]), static_cast<float>(top[2])};
}

Texture makeProceduralTexture(ProceduralPattern pattern, const std::string& name, uint64_t seed,
                              const Eigen::Vector3f& base_bgr, int size) {
  if (size < 8 || (size & (size - 1)) != 0) {
    throw InputError("makeProceduralTexture: size must be a power of two >= 8, got " + std::to_string(size));
  }
  cv::Mat img(size, size, CV_8UC3);
  const auto put = [&](int x, int y, double shade) {
    cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
    for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>(base_bgr[c] * shade);
  };
  std::string pattern_name;
  switch (pattern) {
    case ProceduralPattern::value_noise:
      pattern_name = "value_noise";
      for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
          // Octave sums concentrate around 0.5: stretch the contrast (clamped) for strong corners.
          const double v = std::clamp(0.5 + 2.5 * (fractalNoise(seed, size, x, y, 4, 0.7) - 0.5), 0.0, 1.0);
          put(x, y, 0.3 + 1.3 * v);
        }
      }
      break;
    case ProceduralPattern::tiles: {
      // Staggered rows of tiles (8 per side), each with its own brightness and fine noise,
      // separated by dark grout: many L- and T-corners.
      pattern_name = "tiles";
      const int n = 8;
      const int cell = size / n;
      const int grout = std::max(1, cell / 12);
      for (int y = 0; y < size; ++y) {
        const int row = y / cell;
        const int shift = (row % 2) * cell / 2;
        for (int x = 0; x < size; ++x) {
          const int xs = (x + shift) % size;
          const int col = xs / cell;
          const bool in_grout = (y % cell) < grout || (xs % cell) < grout;
          const double tile = 0.55 + 0.6 * latticeValue(seed, row, col);
          const double fine = fractalNoise(seed + 17, size, x, y, 16, 0.6);
          put(x, y, in_grout ? 0.25 + 0.1 * fine : tile * (0.8 + 0.4 * fine));
        }
      }
      break;
    }
    case ProceduralPattern::blobs:
      pattern_name = "blobs";
      for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
          const double v = fractalNoise(seed, size, x, y, 4, 0.55);
          const double fine = fractalNoise(seed + 3, size, x, y, 32, 0.5);
          put(x, y, (v > 0.5 ? 1.25 : 0.45) * (0.85 + 0.3 * fine));
        }
      }
      break;
    case ProceduralPattern::blank:
      // Painted wall: ±2 % low-frequency shading, nothing a corner detector responds to.
      pattern_name = "blank";
      for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) put(x, y, 0.98 + 0.04 * fractalNoise(seed, size, x, y, 2, 0.3));
      }
      break;
  }
  return Texture::fromImage(img, name, "procedural:" + pattern_name, size);
}

Texture makeGlazedBowlTexture(const std::string& name, uint64_t seed, const Eigen::Vector3f& base_bgr,
                              const Eigen::Vector3f& band_bgr, double band_from_deg, double band_to_deg, int size) {
  if (size < 8 || (size & (size - 1)) != 0) {
    throw InputError("makeGlazedBowlTexture: size must be a power of two >= 8, got " + std::to_string(size));
  }
  if (!(band_from_deg >= 0.0 && band_from_deg <= band_to_deg && band_to_deg <= 180.0)) {
    throw InputError("makeGlazedBowlTexture: expected 0 <= band_from_deg <= band_to_deg <= 180");
  }
  cv::Mat img(size, size, CV_8UC3);
  for (int y = 0; y < size; ++y) {
    const double polar_deg = (y + 0.5) / size * 180.0;
    const bool band = polar_deg >= band_from_deg && polar_deg < band_to_deg;
    const Eigen::Vector3f& c = band ? band_bgr : base_bgr;
    for (int x = 0; x < size; ++x) {
      const double shade = 0.97 + 0.06 * fractalNoise(seed, size, x, y, 2, 0.3);
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<uint8_t>(c[k] * shade);
    }
  }
  return Texture::fromImage(img, name, "procedural:glazed_bowl", size);
}

std::string TextureLibrary::resolveDirectory(const std::string& dir) {
  if (!dir.empty()) return dir;
  const char* env = std::getenv("RGBDVIO_TEXTURE_DIR");
  if (env != nullptr && env[0] != '\0') return std::string(env);
  return "/usr/local/share/rgbdvio/textures";
}

std::shared_ptr<TextureLibrary> TextureLibrary::load(const std::string& dir, const std::vector<std::string>& names,
                                                     bool use_photographs, int max_size) {
  auto lib = std::make_shared<TextureLibrary>();
  lib->directory_ = resolveDirectory(dir);
  const ProceduralPattern patterns[] = {ProceduralPattern::value_noise, ProceduralPattern::tiles,
                                        ProceduralPattern::blobs};
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    cv::Mat img;
    std::string path;
    if (use_photographs) {
      for (const char* ext : {".png", ".jpg"}) {
        const std::filesystem::path p = std::filesystem::path(lib->directory_) / (name + ext);
        std::error_code ec;
        if (std::filesystem::is_regular_file(p, ec)) {
          img = cv::imread(p.string(), cv::IMREAD_COLOR);
          path = p.string();
          if (!img.empty()) break;
        }
      }
    }
    if (!img.empty()) {
      Texture t = Texture::fromImage(img, name, path, max_size);
      t.setMirrored(true);
      lib->add(std::move(t));
    } else {
      // A fixed seed per name, so the fallback scene is the same on every machine.
      uint64_t h = 1469598103934665603ULL;
      for (char c : name) h = (h ^ static_cast<uint8_t>(c)) * 1099511628211ULL;
      const Eigen::Vector3f base(110.0f + static_cast<float>(h % 60), 110.0f + static_cast<float>((h >> 8) % 60),
                                 110.0f + static_cast<float>((h >> 16) % 60));
      lib->add(makeProceduralTexture(patterns[i % 3], name, h, base, std::min(256, floorPowerOfTwo(max_size))));
    }
  }
  return lib;
}

int TextureLibrary::add(Texture texture) {
  const int existing = find(texture.name());
  if (existing >= 0) {
    textures_[static_cast<size_t>(existing)] = std::move(texture);
    return existing;
  }
  textures_.push_back(std::move(texture));
  return size() - 1;
}

int TextureLibrary::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i) {
    if (textures_[static_cast<size_t>(i)].name() == name) return i;
  }
  return -1;
}

int TextureLibrary::photographCount() const {
  int n = 0;
  for (const Texture& t : textures_) n += t.origin().rfind("procedural:", 0) == 0 ? 0 : 1;
  return n;
}

std::string TextureLibrary::description() const {
  std::ostringstream photos;
  std::ostringstream procedural;
  for (const Texture& t : textures_) {
    const bool is_procedural = t.origin().rfind("procedural:", 0) == 0;
    std::ostringstream& os = is_procedural ? procedural : photos;
    if (os.tellp() > 0) os << ", ";
    os << t.name();
    if (is_procedural) os << " (" << t.origin().substr(11) << ")";
  }
  std::ostringstream out;
  out << "photographs from " << directory_ << ": " << (photos.tellp() > 0 ? photos.str() : "none")
      << "; procedural fallback: " << (procedural.tellp() > 0 ? procedural.str() : "none");
  return out.str();
}

}  // namespace rgbdvio::sim
