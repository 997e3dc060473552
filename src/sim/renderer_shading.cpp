// Shading: the colour of a ray's hit (mip-mapped texture sample at the pixel's footprint, tint,
// baked lighting; the bowl's own shadowing) and the incidence cosine the depth sensor needs, and
// the edge anti-aliasing (silhouettes and creases re-traced with 4 rotated-grid samples).
#include "renderer_internal.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace rgbdvio::sim {
namespace {

using detail::kNear;

// log2 for positive finite floats from the exponent bits and a cubic on the mantissa (error
// < 0.01, ample for choosing a mip level).
inline float fastLog2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  // The cubic approximates log2(m) + 1 on [1, 2), hence the exponent bias of 128.
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 0xffu) - 128);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);  // m ∈ [1, 2)
  return e + (-0.34484843f * m + 2.02466578f) * m - 0.67487759f;
}

}  // namespace

void RgbdRenderer::shadePixel(const Prepared& p, float rx, float ry, float t, float u, float v, const Transform& T_w_c,
                              float* rgb, float* cos_incidence) const {
  const float f = static_cast<float>(camera_.focalLength());
  if (!p.bowl) {
    const float a = std::abs(p.nx * rx + p.ny * ry + p.nz);
    *cos_incidence = a / std::sqrt(rx * rx + ry * ry + 1.0f);
    // Pixel footprint on the surface ≈ z / (f |n·r|) metres (1/f rad per pixel at distance t·|r|,
    // foreshortened by the incidence cosine |n·r|/|r|, with the off-axis |r|² of the pixel).
    const float footprint = t / (f * std::max(a, 1e-3f)) * p.texel_per_m;
    const float lod = fastLog2(std::max(footprint, 1e-6f)) + static_cast<float>(opt_.lod_bias);
    const Eigen::Vector3f c = p.tex->sample(u * p.s_scale, v * p.t_scale, lod);
    const float light = opt_.lighting ? p.prim->lightAt(u, v) : 1.0f;
    const Eigen::Vector3f& tint = p.prim->tint;
    rgb[0] = c[0] * tint[0] * light, rgb[1] = c[1] * tint[1] * light, rgb[2] = c[2] * tint[2] * light;
    return;
  }
  shadeBowl(p, rx, ry, t, T_w_c, rgb, cos_incidence);
}

void RgbdRenderer::shadeBowl(const Prepared& p, float rx, float ry, float t, const Transform& T_w_c, float* rgb,
                             float* cos_incidence) const {
  const float f = static_cast<float>(camera_.focalLength());
  const float rn = std::sqrt(rx * rx + ry * ry + 1.0f);
  const Eigen::Vector3d p_c(t * rx, t * ry, t);
  const Eigen::Vector3d n_c = (p_c - Eigen::Vector3d(p.cx, p.cy, p.cz)) / p.r;
  const float a = static_cast<float>(std::abs(n_c.dot(Eigen::Vector3d(rx, ry, 1.0))));
  *cos_incidence = a / rn;
  const Eigen::Vector3d p_w = T_w_c * p_c;
  const Eigen::Vector2d st = p.prim->textureCoords(p_w, p.tex->width(), p.tex->height());
  const float footprint = t / (f * std::max(a, 1e-3f)) * p.texel_per_m;
  const float lod = fastLog2(std::max(footprint, 1e-6f)) + static_cast<float>(opt_.lod_bias);
  const Eigen::Vector3f c = p.tex->sample(static_cast<float>(st.x()), static_cast<float>(st.y()), lod);
  float light = 1.0f;
  if (opt_.lighting) {
    // The inside (seen where the ray runs along the outward normal) is partly shadowed by the rim.
    const bool inside = n_c.dot(Eigen::Vector3d(rx, ry, 1.0)) > 0.0;
    light = static_cast<float>(scene_->irradiance(p_w, T_w_c.rotation() * n_c) * (inside ? 0.75 : 1.0));
  }
  const Eigen::Vector3f& tint = p.prim->tint;
  rgb[0] = c[0] * tint[0] * light, rgb[1] = c[1] * tint[1] * light, rgb[2] = c[2] * tint[2] * light;
}

bool RgbdRenderer::traceSample(const Prepared* begin, const Prepared* end, int px, int py, float rx, float ry,
                               const Transform& T_w_c, float* rgb) const {
  float best_t = std::numeric_limits<float>::infinity(), best_u = 0, best_v = 0;
  const Prepared* best = nullptr;
  for (const Prepared* pp = begin; pp != end; ++pp) {
    const Prepared& p = *pp;
    if (px < p.x0 || px > p.x1 || py < p.y0 || py > p.y1) continue;
    if (!p.bowl) {
      const float t = p.d / (p.nx * rx + p.ny * ry + p.nz);
      if (!(t > kNear && t < best_t)) continue;
      const float u = t * (p.ux * rx + p.uy * ry + p.uz) - p.ou;
      const float v = t * (p.vx * rx + p.vy * ry + p.vz) - p.ov;
      if (u < 0.0f || u > p.su || v < 0.0f || v > p.sv) continue;
      best_t = t, best_u = u, best_v = v, best = &p;
    } else {
      const float a = rx * rx + ry * ry + 1.0f;
      const float bh = rx * p.cx + ry * p.cy + p.cz;
      const float disc = bh * bh - a * (p.cx * p.cx + p.cy * p.cy + p.cz * p.cz - p.r2);
      if (disc < 0.0f) continue;
      const float sq = std::sqrt(disc);
      for (const float t : {(bh - sq) / a, (bh + sq) / a}) {
        if (!(t > kNear && t < best_t)) continue;
        const float h = (t * rx - p.cx) * p.upx + (t * ry - p.cy) * p.upy + (t - p.cz) * p.upz;
        if (h > p.rim) continue;
        best_t = t, best = &p;
        break;
      }
    }
  }
  if (best == nullptr) {
    rgb[0] = rgb[1] = rgb[2] = 0.0f;
    return false;
  }
  float cosi;
  shadePixel(*best, rx, ry, best_t, best_u, best_v, T_w_c, rgb, &cosi);
  return true;
}

void RgbdRenderer::shade(const std::vector<Prepared>& prims, const Transform& T_w_c, Buffers* b, float* rgb) const {
  const size_t n = static_cast<size_t>(w_) * h_;
  // The pose of row y: T_w_c, or its band's under a rolling shutter.
  const auto rowPose = [&](int y) -> const Transform& {
    return b->band_rows > 0 ? b->band_poses[static_cast<size_t>(y / b->band_rows)] : T_w_c;
  };
  for (int y = 0; y < h_; ++y) {
    const Transform& T_row = rowPose(y);
    for (size_t i = static_cast<size_t>(y) * w_, row_end = i + w_; i < row_end; ++i) {
      const int id = b->id[i];
      if (id < 0) {
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = 0.0f;
        continue;
      }
      shadePixel(prims[static_cast<size_t>(id)], ray_x_[i], ray_y_[i], b->z[i], b->u[i], b->v[i], T_row, rgb + 3 * i,
                 &b->cosi[i]);
    }
  }
  if (!opt_.anti_aliasing) return;
  // Silhouettes and creases: a change of primitive, or of depth by more than 5 %, between
  // 4-neighbours. Both pixels of such a pair get 4 rotated-grid samples.
  std::vector<uint8_t> edge(n, 0);
  // By scene primitive: under a rolling shutter one primitive has an entry per band.
  const auto primitiveAt = [&](size_t i) { return b->id[i] < 0 ? -1 : prims[static_cast<size_t>(b->id[i])].index; };
  const auto differ = [&](size_t i, size_t j) {
    if (primitiveAt(i) != primitiveAt(j)) return true;
    return b->id[i] >= 0 && std::abs(b->z[i] - b->z[j]) > 0.05f * std::min(b->z[i], b->z[j]);
  };
  for (int y = 0; y < h_; ++y) {
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      if (x + 1 < w_ && differ(i, i + 1)) edge[i] = edge[i + 1] = 1;
      if (y + 1 < h_ && differ(i, i + w_)) edge[i] = edge[i + w_] = 1;
    }
  }
  static const float kOffsets[4][2] = {{-0.125f, -0.375f}, {0.375f, -0.125f}, {0.125f, 0.375f}, {-0.375f, 0.125f}};
  for (int y = 0; y < h_; ++y) {
    const Prepared* band_first = prims.data();
    const Prepared* band_last = prims.data() + prims.size();
    if (b->band_rows > 0) {
      const size_t k = static_cast<size_t>(y / b->band_rows);
      band_first = prims.data() + b->band_begin[k];
      band_last = prims.data() + b->band_begin[k + 1];
    }
    const Transform& T_row = rowPose(y);
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      if (!edge[i]) continue;
      float acc[3] = {0, 0, 0};
      for (const auto& o : kOffsets) {
        // Rays at sub-pixel positions by bilinear interpolation of the per-pixel ray table
        // (exact without distortion, where the table is affine in the pixel coordinates).
        const int xn = o[0] < 0 ? std::max(0, x - 1) : std::min(w_ - 1, x + 1);
        const int yn = o[1] < 0 ? std::max(0, y - 1) : std::min(h_ - 1, y + 1);
        const float ax = std::abs(o[0]) * static_cast<float>(std::abs(xn - x));
        const float ay = std::abs(o[1]) * static_cast<float>(std::abs(yn - y));
        const size_t i10 = static_cast<size_t>(y) * w_ + xn, i01 = static_cast<size_t>(yn) * w_ + x,
                     i11 = static_cast<size_t>(yn) * w_ + xn;
        const float rx =
            (1 - ay) * ((1 - ax) * ray_x_[i] + ax * ray_x_[i10]) + ay * ((1 - ax) * ray_x_[i01] + ax * ray_x_[i11]);
        const float ry =
            (1 - ay) * ((1 - ax) * ray_y_[i] + ax * ray_y_[i10]) + ay * ((1 - ax) * ray_y_[i01] + ax * ray_y_[i11]);
        float c[3];
        traceSample(band_first, band_last, x, y, rx, ry, T_row, c);
        acc[0] += c[0], acc[1] += c[1], acc[2] += c[2];
      }
      rgb[3 * i] = 0.25f * acc[0], rgb[3 * i + 1] = 0.25f * acc[1], rgb[3 * i + 2] = 0.25f * acc[2];
    }
  }
}

}  // namespace rgbdvio::sim
