// The passes a frame is made of: the colour pass from one pose (global shutter), the
// rolling-shutter colour pass (each band of rows from the pose of its own time), and the depth
// sensor's own pass (depth and incidence, global shutter).
#include "renderer_internal.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace rgbdvio::sim {

void RgbdRenderer::renderColorPass(const Transform& T_w_c, double t_s, Buffers* b, float* rgb) const {
  b->reset();
  b->band_rows = 0;
  prepare(T_w_c, t_s, &b->prims);
  castPrimary(b->prims, b);
  shade(b->prims, T_w_c, b, rgb);
}

// Each band of rows is cast with the pose (and the moving objects) of its own time: the
// primitives are prepared once per band, their pixel boxes cut to the band's rows, and all the
// bands' primitives go into one list that the caster and the shader walk as for one pose.
void RgbdRenderer::renderRollingPass(const FrameCapture& c, Buffers* b, float* rgb) const {
  b->reset();
  const int band = c.band_rows;
  const size_t num_bands = static_cast<size_t>((h_ + band - 1) / band);
  b->band_rows = band;
  b->band_poses.resize(num_bands);
  b->band_begin.assign(num_bands + 1, 0);
  b->prims.clear();
  std::vector<Prepared> one;
  for (size_t k = 0; k < num_bands; ++k) {
    const int y0 = static_cast<int>(k) * band, y1 = std::min(h_, y0 + band) - 1;
    const double dt = c.readout_s * (0.5 * (y0 + y1) / static_cast<double>(h_) - 0.5);
    b->band_poses[k] = c.camera_pose(dt);
    prepare(b->band_poses[k], c.t_s + dt, &one);
    for (Prepared& p : one) {
      p.y0 = std::max(p.y0, y0), p.y1 = std::min(p.y1, y1);
      if (p.y0 <= p.y1) b->prims.push_back(p);
    }
    b->band_begin[k + 1] = b->prims.size();
  }
  castPrimary(b->prims, b);
  shade(b->prims, b->band_poses[num_bands / 2], b, rgb);
}

// Depth and incidence only (the depth sensor's own exposure, with a global shutter).
void RgbdRenderer::renderDepthPass(const Transform& T_w_c, double t_s, Buffers* b) const {
  b->reset();
  b->band_rows = 0;
  prepare(T_w_c, t_s, &b->prims);
  castPrimary(b->prims, b);
  const size_t n = static_cast<size_t>(w_) * h_;
  for (size_t i = 0; i < n; ++i) {
    const int id = b->id[i];
    if (id < 0) continue;
    const Prepared& p = b->prims[static_cast<size_t>(id)];
    const float rx = ray_x_[i], ry = ray_y_[i];
    const float rn = std::sqrt(rx * rx + ry * ry + 1.0f);
    if (!p.bowl) {
      b->cosi[i] = std::abs(p.nx * rx + p.ny * ry + p.nz) / rn;
    } else {
      const float t = b->z[i];
      const float nx = (t * rx - p.cx) / p.r, ny = (t * ry - p.cy) / p.r, nz = (t - p.cz) / p.r;
      b->cosi[i] = std::abs(nx * rx + ny * ry + nz) / rn;
    }
  }
}

}  // namespace rgbdvio::sim
