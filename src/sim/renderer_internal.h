// The renderer's per-pass state, shared by its sources: a scene primitive prepared for ray
// casting in the camera frame, and the per-pixel buffers a pass fills (depth, surface
// coordinates, incidence, primitive id; the pose bands of a rolling shutter). Internal to the
// simulator library.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/sim/renderer.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

namespace rgbdvio::sim {
namespace detail {

constexpr float kNear = 0.01f;  // near clipping distance (z, metres); far below the sensor's range

}  // namespace detail

struct RgbdRenderer::Prepared {
  const ScenePrimitive* prim = nullptr;
  const Texture* tex = nullptr;
  int index = 0;
  bool bowl = false;
  // Quad: plane n·X = d in C; u = t (u·r) − ou, v = t (v·r) − ov for the ray r = (x, y, 1).
  float nx = 0, ny = 0, nz = 0, d = 0;
  float ux = 0, uy = 0, uz = 0, ou = 0, vx = 0, vy = 0, vz = 0, ov = 0;
  float su = 0, sv = 0;
  float s_scale = 0, t_scale = 0, texel_per_m = 0;
  // Bowl: sphere centre, radius², up axis and rim height in C.
  float cx = 0, cy = 0, cz = 0, r = 0, r2 = 0, upx = 0, upy = 0, upz = 0, rim = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // pixel bounding box, inclusive
};

struct RgbdRenderer::Buffers {
  explicit Buffers(size_t n) : z(n), u(n), v(n), cosi(n), id(n) {}
  void reset() {
    std::fill(z.begin(), z.end(), std::numeric_limits<float>::infinity());
    std::fill(id.begin(), id.end(), -1);
  }
  std::vector<float> z, u, v, cosi;
  std::vector<int> id;          // index into prims
  std::vector<Prepared> prims;  // the primitives of the pass, culled and in C
  // Rolling shutter: band k (rows [k·band_rows, (k+1)·band_rows)) has the pose band_poses[k]
  // and the primitives prims[band_begin[k], band_begin[k + 1]); band_rows 0: one pose.
  int band_rows = 0;
  std::vector<Transform> band_poses;
  std::vector<size_t> band_begin;
};

}  // namespace rgbdvio::sim
