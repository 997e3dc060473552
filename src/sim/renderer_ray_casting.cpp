// Ray casting of the primary rays: each scene primitive is moved into the camera frame, clipped
// against the near plane and bounded by a pixel box (prepare), then every pixel ray of its box is
// intersected with it, keeping the nearest hit in the pass's buffers (castPrimary).
#include "renderer_internal.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rgbdvio::sim {
namespace {

using detail::kNear;

// Sutherland–Hodgman clip of a convex polygon against z ≥ kNear.
int clipNear(const Eigen::Vector3d* in, int n, Eigen::Vector3d* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % n];
    const bool ina = a.z() >= kNear, inb = b.z() >= kNear;
    if (ina) out[m++] = a;
    if (ina != inb) out[m++] = a + (kNear - a.z()) / (b.z() - a.z()) * (b - a);
  }
  return m;
}

}  // namespace

void RgbdRenderer::prepare(const Transform& T_w_c, double t_s, std::vector<Prepared>* out) const {
  const Transform T_c_w = T_w_c.inverse();
  const Eigen::Matrix3d R_c_w = T_c_w.rotationMatrix();
  const auto& prims = scene_->primitives();
  out->clear();
  out->reserve(prims.size());
  const std::vector<SceneMover>& movers = scene_->movers();
  ScenePrimitive moved;
  for (size_t k = 0; k < prims.size(); ++k) {
    const ScenePrimitive* spp = &prims[k];
    if (!movers.empty()) {
      const SceneMover* m = scene_->moverOf(k);
      if (m != nullptr) {
        if (t_s < m->t_start_s || t_s > m->t_end_s) continue;  // not in the room yet, or gone
        moved = prims[k];
        moved.origin_w += m->velocity_w * (t_s - m->t_start_s);
        spp = &moved;
      }
    }
    const ScenePrimitive& sp = *spp;
    Prepared p;
    p.prim = &prims[k];  // shading reads its texture, tint and lightmap, which move with it
    p.tex = &scene_->textures().at(sp.texture);
    p.index = static_cast<int>(k);
    double xmin, xmax, ymin, ymax;
    if (sp.kind == ScenePrimitive::Kind::quad) {
      const Eigen::Vector3d o = T_c_w * sp.origin_w;
      const Eigen::Vector3d u = R_c_w * sp.axis_u_w, v = R_c_w * sp.axis_v_w, n = R_c_w * sp.normal_w;
      const double d = n.dot(o);
      if (std::abs(d) < 1e-9) continue;  // the camera lies in the plane: seen edge-on
      Eigen::Vector3d corners[4] = {o, o + sp.size_u_m * u, o + sp.size_u_m * u + sp.size_v_m * v, o + sp.size_v_m * v};
      Eigen::Vector3d clipped[8];
      const int m = clipNear(corners, 4, clipped);
      if (m < 3) continue;
      xmin = ymin = std::numeric_limits<double>::infinity();
      xmax = ymax = -xmin;
      for (int i = 0; i < m; ++i) {
        const double x = clipped[i].x() / clipped[i].z(), y = clipped[i].y() / clipped[i].z();
        xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
      }
      p.nx = static_cast<float>(n.x()), p.ny = static_cast<float>(n.y()), p.nz = static_cast<float>(n.z());
      p.d = static_cast<float>(d);
      p.ux = static_cast<float>(u.x()), p.uy = static_cast<float>(u.y()), p.uz = static_cast<float>(u.z());
      p.vx = static_cast<float>(v.x()), p.vy = static_cast<float>(v.y()), p.vz = static_cast<float>(v.z());
      p.ou = static_cast<float>(o.dot(u)), p.ov = static_cast<float>(o.dot(v));
      p.su = static_cast<float>(sp.size_u_m), p.sv = static_cast<float>(sp.size_v_m);
      p.s_scale = static_cast<float>(p.tex->width() / sp.tile_u_m);
      p.t_scale = static_cast<float>(p.tex->height() / sp.tile_v_m);
      p.texel_per_m = std::max(p.s_scale, p.t_scale);
    } else {
      const Eigen::Vector3d c = T_c_w * sp.origin_w;
      const Eigen::Vector3d up = R_c_w * sp.normal_w;
      const double r = sp.size_u_m;
      if (c.z() + r < kNear) continue;
      p.bowl = true;
      p.cx = static_cast<float>(c.x()), p.cy = static_cast<float>(c.y()), p.cz = static_cast<float>(c.z());
      p.r = static_cast<float>(r), p.r2 = static_cast<float>(r * r);
      p.upx = static_cast<float>(up.x()), p.upy = static_cast<float>(up.y()), p.upz = static_cast<float>(up.z());
      p.rim = static_cast<float>(sp.size_v_m);
      p.texel_per_m = static_cast<float>(p.tex->width() * 2.0 / (2.0 * 3.14159265358979 * r));
      if (c.z() - r < kNear) {  // the sphere reaches behind the near plane: no tight box
        xmin = ymin = -std::numeric_limits<double>::infinity();
        xmax = ymax = std::numeric_limits<double>::infinity();
      } else {
        xmin = ymin = std::numeric_limits<double>::infinity();
        xmax = ymax = -xmin;
        for (int i = 0; i < 8; ++i) {
          const Eigen::Vector3d q = c + r * Eigen::Vector3d(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
          xmin = std::min(xmin, q.x() / q.z()), xmax = std::max(xmax, q.x() / q.z());
          ymin = std::min(ymin, q.y() / q.z()), ymax = std::max(ymax, q.y() / q.z());
        }
      }
    }
    // Normalized box → pixel box (cull what lies outside the field of view).
    xmin = std::max(xmin, static_cast<double>(ray_x_min_)), xmax = std::min(xmax, static_cast<double>(ray_x_max_));
    ymin = std::max(ymin, static_cast<double>(ray_y_min_)), ymax = std::min(ymax, static_cast<double>(ray_y_max_));
    if (xmin > xmax || ymin > ymax) continue;
    double px0, px1, py0, py1;
    if (!camera_.hasDistortion()) {
      px0 = camera_.fx() * xmin + camera_.cx(), px1 = camera_.fx() * xmax + camera_.cx();
      py0 = camera_.fy() * ymin + camera_.cy(), py1 = camera_.fy() * ymax + camera_.cy();
    } else {  // distortion bends straight lines: bound a grid of points over the box
      px0 = py0 = std::numeric_limits<double>::infinity();
      px1 = py1 = -px0;
      for (int j = 0; j <= 8; ++j) {
        for (int i = 0; i <= 8; ++i) {
          const Eigen::Vector2d uv = camera_.normalizedToPixel(
              Eigen::Vector2d(xmin + (xmax - xmin) * i / 8.0, ymin + (ymax - ymin) * j / 8.0));
          px0 = std::min(px0, uv.x()), px1 = std::max(px1, uv.x()), py0 = std::min(py0, uv.y()),
          py1 = std::max(py1, uv.y());
        }
      }
      px0 -= 2, py0 -= 2, px1 += 2, py1 += 2;
    }
    p.x0 = std::max(0, static_cast<int>(std::floor(px0)) - 1);
    p.x1 = std::min(w_ - 1, static_cast<int>(std::ceil(px1)) + 1);
    p.y0 = std::max(0, static_cast<int>(std::floor(py0)) - 1);
    p.y1 = std::min(h_ - 1, static_cast<int>(std::ceil(py1)) + 1);
    if (p.x0 > p.x1 || p.y0 > p.y1) continue;
    out->push_back(p);
  }
}

void RgbdRenderer::castPrimary(const std::vector<Prepared>& prims, Buffers* b) const {
  float* zb = b->z.data();
  float* ub = b->u.data();
  float* vb = b->v.data();
  int* ib = b->id.data();
  for (size_t k = 0; k < prims.size(); ++k) {
    const Prepared& p = prims[k];
    const int id = static_cast<int>(k);
    for (int y = p.y0; y <= p.y1; ++y) {
      const size_t row = static_cast<size_t>(y) * w_;
      const float* rxs = ray_x_.data() + row;
      const float* rys = ray_y_.data() + row;
      if (!p.bowl) {
        for (int x = p.x0; x <= p.x1; ++x) {
          const float rx = rxs[x], ry = rys[x];
          const float a = p.nx * rx + p.ny * ry + p.nz;
          const float t = p.d / a;  // z of the hit, since the ray's z is 1
          if (!(t > kNear && t < zb[row + x])) continue;
          const float u = t * (p.ux * rx + p.uy * ry + p.uz) - p.ou;
          if (u < 0.0f || u > p.su) continue;
          const float v = t * (p.vx * rx + p.vy * ry + p.vz) - p.ov;
          if (v < 0.0f || v > p.sv) continue;
          zb[row + x] = t;
          ub[row + x] = u;
          vb[row + x] = v;
          ib[row + x] = id;
        }
      } else {
        const float cc = p.cx * p.cx + p.cy * p.cy + p.cz * p.cz - p.r2;
        for (int x = p.x0; x <= p.x1; ++x) {
          const float rx = rxs[x], ry = rys[x];
          // |t r − c|² = R²: t² r·r − 2 t r·c + c·c − R² = 0
          const float a = rx * rx + ry * ry + 1.0f;
          const float bh = rx * p.cx + ry * p.cy + p.cz;
          const float disc = bh * bh - a * cc;
          if (disc < 0.0f) continue;
          const float sq = std::sqrt(disc);
          for (const float t : {(bh - sq) / a, (bh + sq) / a}) {
            if (!(t > kNear && t < zb[row + x])) continue;
            const float h = (t * rx - p.cx) * p.upx + (t * ry - p.cy) * p.upy + (t - p.cz) * p.upz;
            if (h > p.rim) continue;
            zb[row + x] = t;
            ib[row + x] = id;
            break;
          }
        }
      }
    }
  }
}

}  // namespace rgbdvio::sim
