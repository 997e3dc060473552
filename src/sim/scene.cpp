// Indoor room construction around a trajectory, baked lighting and brute-force ray casting.
#include <rgbdvio/error.h>
#include <rgbdvio/sim/scene.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <sstream>

namespace rgbdvio::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void requirePositive(double v, const char* field) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw ConfigError(std::string("SceneOptions.") + field + ": expected a finite value > 0, got " + std::to_string(v));
  }
}
void requireNonNegative(double v, const char* field) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw ConfigError(std::string("SceneOptions.") + field + ": expected a finite value >= 0, got " +
                      std::to_string(v));
  }
}

// The photographs the room uses (cmake/fetch_textures.sh installs them); any missing one becomes
// a procedural texture.
const std::vector<std::string>& roomTextureNames() {
  static const std::vector<std::string> names = {
      "brick",  "gravel", "grass", "moon",  "coffee",          "chelsea",          "astronaut",         "rocket",
      "camera", "page",   "text",  "coins", "motorcycle_left", "motorcycle_right", "hubble_deep_field", "retina",
      "color",  "ihc"};
  return names;
}

}  // namespace

void SceneOptions::validate() const {
  if (texture_max_size < 8) throw ConfigError("SceneOptions.texture_max_size: expected >= 8");
  requirePositive(floor_below_m, "floor_below_m");
  requirePositive(ceiling_above_m, "ceiling_above_m");
  requirePositive(wall_margin_long_m, "wall_margin_long_m");
  requirePositive(wall_margin_short_m, "wall_margin_short_m");
  requireNonNegative(wall_margin_jitter_m, "wall_margin_jitter_m");
  if (wall_margin_jitter_m >= std::min(wall_margin_long_m, wall_margin_short_m)) {
    throw ConfigError("SceneOptions.wall_margin_jitter_m: expected below both wall margins");
  }
  if (furniture_count < 0 || furniture_count > 200) throw ConfigError("SceneOptions.furniture_count: expected 0..200");
  requireNonNegative(furniture_clearance_m, "furniture_clearance_m");
  if (posters_per_wall < 0 || posters_per_wall > 20) throw ConfigError("SceneOptions.posters_per_wall: expected 0..20");
  if (blank_walls < 0 || blank_walls > 4) throw ConfigError("SceneOptions.blank_walls: expected 0..4");
  requirePositive(target_distance_min_m, "target_distance_min_m");
  if (!(target_distance_max_m >= target_distance_min_m)) {
    throw ConfigError("SceneOptions.target_distance_max_m: expected >= target_distance_min_m");
  }
  requirePositive(bowl_radius_m, "bowl_radius_m");
  requirePositive(table_height_m, "table_height_m");
  if (table_height_m >= floor_below_m + 0.5) {
    throw ConfigError(
        "SceneOptions.table_height_m: expected below floor_below_m + 0.5 (the table would be above the camera)");
  }
  requireNonNegative(ambient_light, "ambient_light");
  requireNonNegative(lamp_intensity, "lamp_intensity");
  requirePositive(lamp_spacing_m, "lamp_spacing_m");
  requirePositive(lamp_falloff_m, "lamp_falloff_m");
  requirePositive(lightmap_cell_m, "lightmap_cell_m");
}

// ---------------------------------------------------------------------------------------------
Eigen::Vector2d ScenePrimitive::textureCoords(const Eigen::Vector3d& p_w, int texture_width, int texture_height) const {
  if (kind == Kind::quad) {
    const Eigen::Vector3d d = p_w - origin_w;
    return {d.dot(axis_u_w) / tile_u_m * texture_width, d.dot(axis_v_w) / tile_v_m * texture_height};
  }
  // Bowl: azimuth around the up axis (two repeats around) and the polar angle from the bottom.
  const Eigen::Vector3d d = (p_w - origin_w) / size_u_m;
  const double phi = std::atan2(d.dot(axis_v_w), d.dot(axis_u_w)) + kPi;
  const double theta = std::acos(std::clamp(-d.dot(normal_w), -1.0, 1.0));
  return {phi / (2.0 * kPi) * 2.0 * texture_width, theta / kPi * texture_height};
}

bool intersectPrimitive(const ScenePrimitive& prim, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                        double* t) {
  if (prim.kind == ScenePrimitive::Kind::quad) {
    const double denom = prim.normal_w.dot(d);
    if (std::abs(denom) < 1e-15) return false;
    const double tt = prim.normal_w.dot(prim.origin_w - o) / denom;
    if (!(tt > t_min)) return false;
    const Eigen::Vector3d q = o + tt * d - prim.origin_w;
    const double u = q.dot(prim.axis_u_w);
    const double v = q.dot(prim.axis_v_w);
    if (u < 0.0 || u > prim.size_u_m || v < 0.0 || v > prim.size_v_m) return false;
    *t = tt;
    return true;
  }
  // |o + t d − c|² = R²; keep the nearest root below the rim plane.
  const Eigen::Vector3d oc = o - prim.origin_w;
  const double a = d.squaredNorm();
  const double b = oc.dot(d);
  const double c = oc.squaredNorm() - prim.size_u_m * prim.size_u_m;
  const double disc = b * b - a * c;
  if (disc < 0.0) return false;
  const double sq = std::sqrt(disc);
  for (const double tt : {(-b - sq) / a, (-b + sq) / a}) {
    if (tt > t_min && (oc + tt * d).dot(prim.normal_w) <= prim.size_v_m) {
      *t = tt;
      return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
Scene::Scene(std::shared_ptr<const TextureLibrary> textures, const Eigen::Vector3d& up_w)
    : textures_(std::move(textures)), up_w_(up_w.normalized()) {
  if (!textures_ || textures_->size() == 0)
    throw InputError("Scene: needs a texture library with at least one texture");
  if (!up_w.allFinite() || up_w.norm() < 1e-9)
    throw InputError("Scene: the up direction must be a finite non-zero vector");
}

int Scene::addQuad(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& axis_u_w, const Eigen::Vector3d& axis_v_w,
                   double size_u_m, double size_v_m, int texture, double tile_u_m, double tile_v_m,
                   const Eigen::Vector3f& tint, const std::string& label) {
  if (texture < 0 || texture >= textures_->size()) {
    throw InputError("Scene::addQuad(" + label + "): texture index " + std::to_string(texture) + " out of range");
  }
  if (!(size_u_m > 0.0 && size_v_m > 0.0 && tile_u_m > 0.0 && tile_v_m > 0.0)) {
    throw InputError("Scene::addQuad(" + label + "): sizes and tile lengths must be > 0");
  }
  ScenePrimitive p;
  p.kind = ScenePrimitive::Kind::quad;
  p.origin_w = origin_w;
  p.axis_u_w = axis_u_w.normalized();
  p.axis_v_w = (axis_v_w - axis_v_w.dot(p.axis_u_w) * p.axis_u_w).normalized();
  p.normal_w = p.axis_u_w.cross(p.axis_v_w);
  if (!p.axis_u_w.allFinite() || !p.axis_v_w.allFinite()) {
    throw InputError("Scene::addQuad(" + label + "): axes must be finite and not parallel");
  }
  p.size_u_m = size_u_m;
  p.size_v_m = size_v_m;
  p.texture = texture;
  p.tile_u_m = tile_u_m;
  p.tile_v_m = tile_v_m;
  p.tint = tint;
  p.label = label;
  primitives_.push_back(std::move(p));
  return static_cast<int>(primitives_.size()) - 1;
}

void Scene::addBox(const Transform& T_w_box, const Eigen::Vector3d& size_m, const std::vector<int>& textures,
                   double tile_m, const Eigen::Vector3f& tint, const std::string& label, bool with_bottom) {
  const size_t faces = with_bottom ? 6 : 5;
  if (textures.size() != faces && textures.size() != 1) {
    throw InputError("Scene::addBox(" + label + "): expected 1 or " + std::to_string(faces) + " textures");
  }
  const auto tex = [&](size_t i) { return textures.size() == 1 ? textures[0] : textures[i]; };
  const Eigen::Matrix3d R = T_w_box.rotationMatrix();
  const Eigen::Vector3d ex = R.col(0), ey = R.col(1), ez = R.col(2);
  const double hx = 0.5 * size_m.x(), hy = 0.5 * size_m.y(), h = size_m.z();
  const Eigen::Vector3d c = T_w_box.translation();
  // Side faces: u horizontal, v down (−z), so that normal = u × v points outward.
  const Eigen::Vector3d top = c + h * ez;
  addQuad(top + hx * ex + hy * ey, -ey, -ez, size_m.y(), h, tex(0), tile_m, tile_m, tint, label);         // +x
  addQuad(top - hx * ex - hy * ey, ey, -ez, size_m.y(), h, tex(1), tile_m, tile_m, tint, label);          // −x
  addQuad(top - hx * ex + hy * ey, ex, -ez, size_m.x(), h, tex(2), tile_m, tile_m, tint, label);          // +y
  addQuad(top + hx * ex - hy * ey, -ex, -ez, size_m.x(), h, tex(3), tile_m, tile_m, tint, label);         // −y
  addQuad(top - hx * ex - hy * ey, ex, ey, size_m.x(), size_m.y(), tex(4), tile_m, tile_m, tint, label);  // top
  if (with_bottom) {
    addQuad(c - hx * ex + hy * ey, ex, -ey, size_m.x(), size_m.y(), tex(5), tile_m, tile_m, tint, label);
  }
}

int Scene::addBowl(const Eigen::Vector3d& bottom_w, double sphere_radius_m, double depth_m, int texture,
                   const Eigen::Vector3f& tint, const std::string& name) {
  if (!(sphere_radius_m > 0.0) || !(depth_m > 0.0) || depth_m >= 2.0 * sphere_radius_m) {
    throw InputError("Scene::addBowl: expected radius > 0 and 0 < depth < 2·radius");
  }
  if (texture < 0 || texture >= textures_->size()) throw InputError("Scene::addBowl: texture index out of range");
  ScenePrimitive p;
  p.kind = ScenePrimitive::Kind::bowl;
  p.origin_w = bottom_w + sphere_radius_m * up_w_;
  p.normal_w = up_w_;
  // Any horizontal reference axis for the azimuth of the texture.
  const Eigen::Vector3d ref = std::abs(up_w_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  p.axis_u_w = (ref - ref.dot(up_w_) * up_w_).normalized();
  p.axis_v_w = up_w_.cross(p.axis_u_w);
  p.size_u_m = sphere_radius_m;
  p.size_v_m = depth_m - sphere_radius_m;  // rim plane height above the sphere centre
  p.texture = texture;
  p.tint = tint;
  p.label = name;
  primitives_.push_back(std::move(p));

  TargetObject t;
  t.name = name;
  t.T_w_o =
      Transform(Eigen::Matrix3d(
                    (Eigen::Matrix3d() << primitives_.back().axis_u_w, primitives_.back().axis_v_w, up_w_).finished()),
                bottom_w);
  t.radius_m = std::sqrt(
      std::max(0.0, sphere_radius_m * sphere_radius_m - (depth_m - sphere_radius_m) * (depth_m - sphere_radius_m)));
  if (depth_m > sphere_radius_m) t.radius_m = sphere_radius_m;  // deeper than a hemisphere: widest at the equator
  t.height_m = depth_m;
  t.center_w = bottom_w + 0.5 * depth_m * up_w_;
  target_ = t;
  return static_cast<int>(primitives_.size()) - 1;
}

void Scene::setLighting(double ambient, double lamp_intensity, double lamp_falloff_m,
                        std::vector<Eigen::Vector3d> lamps_w) {
  ambient_ = ambient;
  lamp_intensity_ = lamp_intensity;
  lamp_falloff_m_ = lamp_falloff_m;
  lamps_w_ = std::move(lamps_w);
}

double Scene::irradiance(const Eigen::Vector3d& p_w, const Eigen::Vector3d& n_w) const {
  double e = ambient_;
  for (const Eigen::Vector3d& lamp : lamps_w_) {
    const Eigen::Vector3d d = lamp - p_w;
    const double dist = d.norm();
    if (dist < 1e-9) continue;
    const double cos_theta = std::abs(n_w.dot(d)) / dist;  // surfaces are lit on the side they are seen from
    e += lamp_intensity_ * cos_theta / (1.0 + (dist / lamp_falloff_m_) * (dist / lamp_falloff_m_));
  }
  return e;
}

void Scene::bakeLighting(double cell_m) {
  for (ScenePrimitive& p : primitives_) {
    if (p.kind != ScenePrimitive::Kind::quad) continue;
    p.light_nu = std::clamp(static_cast<int>(std::ceil(p.size_u_m / cell_m)) + 1, 2, 64);
    p.light_nv = std::clamp(static_cast<int>(std::ceil(p.size_v_m / cell_m)) + 1, 2, 64);
    p.lightmap.resize(static_cast<size_t>(p.light_nu * p.light_nv));
    for (int j = 0; j < p.light_nv; ++j) {
      for (int i = 0; i < p.light_nu; ++i) {
        const Eigen::Vector3d q = p.origin_w + p.size_u_m * i / (p.light_nu - 1) * p.axis_u_w +
                                  p.size_v_m * j / (p.light_nv - 1) * p.axis_v_w;
        p.lightmap[static_cast<size_t>(j * p.light_nu + i)] = static_cast<float>(irradiance(q, p.normal_w));
      }
    }
  }
}

void Scene::addMover(size_t first_primitive, const Eigen::Vector3d& velocity_w, double t_start_s, double t_end_s) {
  if (first_primitive >= primitives_.size()) throw InputError("Scene::addMover: no primitives after the first index");
  if (!(t_start_s < t_end_s) || !velocity_w.allFinite()) {
    throw InputError("Scene::addMover: needs t_start < t_end and a finite velocity");
  }
  for (const SceneMover& m : movers_) {
    if (first_primitive < m.first_primitive + m.num_primitives) {
      throw InputError("Scene::addMover: the primitives overlap those of another mover");
    }
  }
  movers_.push_back({first_primitive, primitives_.size() - first_primitive, velocity_w, t_start_s, t_end_s});
}

const SceneMover* Scene::moverOf(size_t k) const {
  for (const SceneMover& m : movers_) {
    if (k >= m.first_primitive && k < m.first_primitive + m.num_primitives) return &m;
  }
  return nullptr;
}

SceneHit Scene::raycast(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& direction_w, double t_min) const {
  SceneHit best;
  for (size_t i = 0; i < primitives_.size(); ++i) {
    double t = 0.0;
    if (intersectPrimitive(primitives_[i], origin_w, direction_w, t_min, &t) && (!best.hit || t < best.t)) {
      best.hit = true;
      best.t = t;
      best.primitive = static_cast<int>(i);
    }
  }
  if (best.hit) best.p_w = origin_w + best.t * direction_w;
  return best;
}

std::string Scene::summary() const {
  return summary_;
}

// ---------------------------------------------------------------------------------------------
// Lays out the room in its own frame R (x along the trajectory's principal horizontal axis,
// z up, floor at z = 0) and converts everything to W.
class SceneBuilder {
 public:
  SceneBuilder(const std::vector<Eigen::Vector3d>& points_w, const std::vector<Eigen::Vector3d>* view_dirs_w,
               const Eigen::Vector3d& gravity_dir_w, const SceneOptions& options, uint64_t seed)
      : opt_(options), rng_(seed), points_w_(points_w), view_dirs_w_(view_dirs_w) {
    opt_.validate();
    if (points_w.empty()) throw InputError("Scene::buildIndoorRoom: the trajectory has no points");
    for (const Eigen::Vector3d& p : points_w) {
      if (!p.allFinite()) throw InputError("Scene::buildIndoorRoom: the trajectory has a non-finite point");
    }
    if (!gravity_dir_w.allFinite() || gravity_dir_w.norm() < 1e-9) {
      throw InputError("Scene::buildIndoorRoom: gravity_dir_w must be a finite non-zero vector");
    }
    up_w_ = -gravity_dir_w.normalized();
  }

  Scene build() {
    auto lib = TextureLibrary::load(opt_.texture_dir, roomTextureNames(), opt_.use_photographs, opt_.texture_max_size);
    tex_ceiling_ = lib->add(
        makeProceduralTexture(ProceduralPattern::tiles, "ceiling_panels", 7, Eigen::Vector3f(215, 215, 210), 256));
    tex_blank_ = lib->add(
        makeProceduralTexture(ProceduralPattern::blank, "blank_paint", 11, Eigen::Vector3f(200, 205, 210), 64));
    if (opt_.bowl_finish == SceneOptions::BowlFinish::glazed) {
      // White glaze, a blue band from 55° to 70° of polar angle (the rim is at about 78°).
      tex_bowl_ = lib->add(makeGlazedBowlTexture("glazed_bowl", 13, Eigen::Vector3f(232, 238, 240),
                                                 Eigen::Vector3f(150, 80, 40), 55.0, 70.0, 256));
    }
    lib_ = lib;
    Scene scene(lib, up_w_);
    frame();
    walls(scene);
    target(scene);
    furniture(scene);
    lights(scene);
    scene.bakeLighting(opt_.lightmap_cell_m);
    scene.T_w_room_ = Transform(R_w_r_, p_w_r_);
    scene.room_size_ = size_;
    std::ostringstream os;
    os << "room " << size_.x() << " x " << size_.y() << " x " << size_.z() << " m, " << scene.primitives().size()
       << " surfaces, " << furniture_placed_ << " furniture, target '" << scene.target().name << "' at "
       << scene.target().center_w.transpose() << " (" << target_note_ << "); textures: " << lib->description();
    scene.summary_ = os.str();
    return scene;
  }

 private:
  int tex(const std::string& name) const { return lib_->find(name); }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  Eigen::Vector3d toW(const Eigen::Vector3d& p_r) const { return R_w_r_ * p_r + p_w_r_; }
  Eigen::Vector3d dirW(const Eigen::Vector3d& d_r) const { return R_w_r_ * d_r; }

  void frame() {
    // Principal horizontal axis of the trajectory (PCA of the points projected on the floor).
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points_w_) mean += p;
    mean /= static_cast<double>(points_w_.size());
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - up_w_ * up_w_.transpose();
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& p : points_w_) {
      const Eigen::Vector3d d = P * (p - mean);
      C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Eigen::Vector3d ex = P * es.eigenvectors().col(2);
    if (ex.norm() < 1e-6) {  // a vertical or single-point trajectory: any horizontal axis
      const Eigen::Vector3d ref = std::abs(up_w_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      ex = P * ref;
    }
    ex.normalize();
    const Eigen::Vector3d ey = up_w_.cross(ex);
    R_w_r_ << ex, ey, up_w_;
    // Points in the room frame (origin at `mean` for now) and their bounding box.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    for (const auto& p : points_w_) {
      const Eigen::Vector3d q = R_w_r_.transpose() * (p - mean);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double j = opt_.wall_margin_jitter_m;
    const double x0 = lo.x() - opt_.wall_margin_long_m + uniform(-j, j);
    const double x1 = hi.x() + opt_.wall_margin_long_m + uniform(-j, j);
    const double y0 = lo.y() - opt_.wall_margin_short_m + uniform(-j, j);
    const double y1 = hi.y() + opt_.wall_margin_short_m + uniform(-j, j);
    const double z0 = lo.z() - opt_.floor_below_m;
    const double z1 = hi.z() + opt_.ceiling_above_m;
    p_w_r_ = mean + R_w_r_ * Eigen::Vector3d(x0, y0, z0);
    size_ = Eigen::Vector3d(x1 - x0, y1 - y0, z1 - z0);
    points_r_.reserve(points_w_.size());
    const size_t step = std::max<size_t>(1, points_w_.size() / 3000);
    for (size_t i = 0; i < points_w_.size(); i += step)
      points_r_.push_back(R_w_r_.transpose() * (points_w_[i] - p_w_r_));
  }

  void walls(Scene& scene) {
    const double X = size_.x(), Y = size_.y(), Z = size_.z();
    const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY(), ez = Eigen::Vector3d::UnitZ();
    // Floor: u = x, v = −y (normal x × −y = −z? we want +z: u = x, v = y).
    scene.addQuad(toW({0, 0, 0}), dirW(ex), dirW(ey), X, Y, tex("gravel"), 1.2, 1.2,
                  Eigen::Vector3f(0.75f, 0.85f, 0.95f), "floor");
    const int ceiling_tex = opt_.blank_ceiling ? tex_blank_ : tex_ceiling_;
    // The ceiling gets little direct light from lamps hanging just below it; brighten it for the
    // light it receives by reflection.
    scene.addQuad(toW({0, Y, Z}), dirW(ex), dirW(-ey), X, Y, ceiling_tex, 2.4, 2.4, Eigen::Vector3f::Constant(1.5f),
                  "ceiling");
    // Walls, looking inward, u along the wall, v down. Which ones are blank is seeded.
    struct Wall {
      Eigen::Vector3d origin, u;
      double length;
    };
    const Wall w[4] = {{{0, 0, Z}, ex, X},   // y = 0, normal +y: ex × −ez = +ey
                       {{X, Y, Z}, -ex, X},  // y = Y, normal −y
                       {{0, Y, Z}, -ey, Y},  // x = 0, normal +x: −ey × −ez = +ex
                       {{X, 0, Z}, ey, Y}};  // x = X, normal −x
    std::vector<int> order = {0, 1, 2, 3};
    std::shuffle(order.begin(), order.end(), rng_);
    const char* wall_textures[] = {"brick", "moon", "grass", "brick"};
    const Eigen::Vector3f wall_tints[] = {
        {0.55f, 0.65f, 0.95f}, {0.85f, 0.9f, 0.95f}, {0.8f, 0.95f, 0.85f}, {0.7f, 0.75f, 0.9f}};
    const char* posters[] = {
        "astronaut", "chelsea", "coffee", "rocket", "motorcycle_left", "camera", "hubble_deep_field", "coins",
        "retina",    "color",   "page",   "ihc"};
    int poster_index = static_cast<int>(uniform(0, 12));
    for (int k = 0; k < 4; ++k) {
      const int i = order[static_cast<size_t>(k)];
      const bool blank = k < opt_.blank_walls;
      const Eigen::Vector3d n = w[i].u.cross(-ez);
      blank_[static_cast<size_t>(i)] = blank;
      scene.addQuad(toW(w[i].origin), dirW(w[i].u), dirW(-ez), w[i].length, Z,
                    blank ? tex_blank_ : tex(wall_textures[i]), blank ? 3.0 : 2.0, blank ? 3.0 : 2.0,
                    blank ? Eigen::Vector3f::Ones() : wall_tints[i], blank ? "wall_blank" : "wall");
      if (blank) continue;
      // Posters: non-overlapping spans along the wall, 1.0–1.9 m above the floor.
      std::vector<std::pair<double, double>> spans;
      for (int p = 0, tries = 0; p < opt_.posters_per_wall && tries < 50; ++tries) {
        const double width = uniform(0.8, 1.6);
        const int t = tex(posters[poster_index % 12]);
        const Texture& texture = lib_->at(t);
        const double height = std::min(1.2, width * texture.height() / texture.width());
        const double a = uniform(0.3, w[i].length - width - 0.3);
        if (a < 0.3) break;
        bool overlap = false;
        for (const auto& s : spans) overlap |= a < s.second + 0.2 && a + width > s.first - 0.2;
        if (overlap) continue;
        spans.emplace_back(a, a + width);
        const double top = std::min(Z - 0.2, uniform(1.6, 2.1));
        const Eigen::Vector3d o = w[i].origin + a * w[i].u - (Z - top) * ez + 0.01 * n;
        scene.addQuad(toW(o), dirW(w[i].u), dirW(-ez), width, height, t, width, height, Eigen::Vector3f::Ones(),
                      "poster");
        ++poster_index;
        ++p;
      }
    }
  }

  // Horizontal distance from the trajectory to a rectangle footprint (centre c, half sizes, yaw).
  double clearance(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw) const {
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    double best = 1e300;
    for (const auto& p : points_r_) {
      const Eigen::Vector2d d(p.x() - c.x(), p.y() - c.y());
      const Eigen::Vector2d l(cy * d.x() + sy * d.y(), -sy * d.x() + cy * d.y());
      const Eigen::Vector2d out = (l.cwiseAbs() - half).cwiseMax(0.0);
      best = std::min(best, out.norm());
    }
    return best;
  }

  // Inside the room and not overlapping what is already placed (bounding circles).
  bool freeOfFurniture(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw) const {
    const double radius = half.norm();
    for (const auto& f : placed_) {
      if ((f.first - c).norm() < 0.9 * (radius + f.second)) return false;
    }
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    for (int sx : {-1, 1}) {
      for (int sz : {-1, 1}) {
        const Eigen::Vector2d q =
            c + Eigen::Vector2d(cy * sx * half.x() - sy * sz * half.y(), sy * sx * half.x() + cy * sz * half.y());
        if (q.x() < 0.01 || q.y() < 0.01 || q.x() > size_.x() - 0.01 || q.y() > size_.y() - 0.01) return false;
      }
    }
    return true;
  }

  void addTable(Scene& scene, const Eigen::Vector2d& c, double yaw, const Eigen::Vector2d& size, double height) {
    const Eigen::Matrix3d R_r_t = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Transform T_w_t(Eigen::Matrix3d(R_w_r_ * R_r_t), toW({c.x(), c.y(), 0.0}));
    const double slab = 0.04, leg = 0.05;
    const Eigen::Vector3f wood(0.45f, 0.6f, 0.8f);
    scene.addBox(T_w_t * Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, height - slab)),
                 {size.x(), size.y(), slab},
                 {tex("coins"), tex("coins"), tex("coins"), tex("coins"), tex("grass"), tex("coins")}, 0.8, wood,
                 "table", true);
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const Eigen::Vector3d at(sx * (0.5 * size.x() - leg), sy * (0.5 * size.y() - leg), 0.0);
        scene.addBox(T_w_t * Transform(Eigen::Quaterniond::Identity(), at), {leg, leg, height - slab}, {tex("moon")},
                     0.5, Eigen::Vector3f(0.35f, 0.35f, 0.4f), "table_leg");
      }
    }
  }

  // The bowl on a table where a viewpoint sees it: for each candidate viewpoint (the first
  // poses, or the first point with the direction the trajectory first moves) and distance, the
  // first table footprint clear of the trajectory and inside the room.
  void target(Scene& scene) {
    struct View {
      Eigen::Vector3d p_r, dir_r;
    };
    std::vector<View> views;
    const size_t n = points_w_.size();
    if (view_dirs_w_ != nullptr) {
      const size_t last = std::max<size_t>(1, n / 5);
      const size_t step = std::max<size_t>(1, last / 40);
      for (size_t i = 0; i < last; i += step) {
        views.push_back({R_w_r_.transpose() * (points_w_[i] - p_w_r_), R_w_r_.transpose() * (*view_dirs_w_)[i]});
      }
      target_note_ = "placed in view of a camera pose";
    } else {
      Eigen::Vector3d dir = Eigen::Vector3d::Zero();
      for (size_t i = 1; i < n; ++i) {
        Eigen::Vector3d d = R_w_r_.transpose() * (points_w_[i] - points_w_[0]);
        d.z() = 0.0;
        if (d.norm() > 0.5) {
          dir = d.normalized();
          break;
        }
      }
      if (dir.norm() < 0.5) dir = Eigen::Vector3d::UnitX();
      const Eigen::Vector3d p0 = R_w_r_.transpose() * (points_w_[0] - p_w_r_);
      for (double yaw : {0.0, 0.3, -0.3, 0.6, -0.6, 1.0, -1.0, kPi}) {
        views.push_back({p0, Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * dir});
      }
      target_note_ = "placed ahead of the first point along the initial motion (no camera poses given)";
    }
    const Eigen::Vector2d table_size(1.0, 0.6);
    const double bowl_depth = 0.8 * opt_.bowl_radius_m;
    const double h = opt_.table_height_m;
    const double cos_max = std::cos(20.0 * kPi / 180.0);
    for (const View& v : views) {
      Eigen::Vector3d horiz(v.dir_r.x(), v.dir_r.y(), 0.0);
      if (horiz.norm() < 0.2) continue;  // looking (nearly) straight up or down
      horiz.normalize();
      for (double d = opt_.target_distance_min_m; d <= opt_.target_distance_max_m + 1e-9; d += 0.1) {
        const Eigen::Vector3d bowl = v.p_r + d * horiz;
        const Eigen::Vector3d bowl_centre(bowl.x(), bowl.y(), h + 0.5 * bowl_depth);
        const Eigen::Vector3d to = (bowl_centre - v.p_r).normalized();
        if (view_dirs_w_ != nullptr && to.dot(v.dir_r.normalized()) < cos_max) continue;
        const double yaw = std::atan2(horiz.y(), horiz.x()) + 0.5 * kPi;  // long side across the view
        const Eigen::Vector2d c(bowl.x(), bowl.y());
        if (!freeOfFurniture(c, 0.5 * table_size, yaw) || clearance(c, 0.5 * table_size, yaw) < 0.25) continue;
        placeTableWithBowl(scene, c, yaw, table_size, bowl_depth);
        return;
      }
    }
    // No clear spot: put it beside the first point anyway (the camera may pass near it).
    const Eigen::Vector3d p0 = R_w_r_.transpose() * (points_w_[0] - p_w_r_);
    Eigen::Vector2d c(p0.x() + opt_.target_distance_min_m, p0.y());
    c = c.cwiseMax(Eigen::Vector2d(0.7, 0.7)).cwiseMin(Eigen::Vector2d(size_.x() - 0.7, size_.y() - 0.7));
    target_note_ = "no spot clear of the trajectory was found; placed beside the first point";
    placeTableWithBowl(scene, c, 0.0, table_size, bowl_depth);
  }

  void placeTableWithBowl(Scene& scene, const Eigen::Vector2d& c, double yaw, const Eigen::Vector2d& table_size,
                          double bowl_depth) {
    addTable(scene, c, yaw, table_size, opt_.table_height_m);
    placed_.emplace_back(c, 0.6);
    if (opt_.bowl_finish == SceneOptions::BowlFinish::glazed) {
      scene.addBowl(toW({c.x(), c.y(), opt_.table_height_m}), opt_.bowl_radius_m, bowl_depth, tex_bowl_,
                    Eigen::Vector3f(1.0f, 1.0f, 1.0f), "bowl");
    } else {
      scene.addBowl(toW({c.x(), c.y(), opt_.table_height_m}), opt_.bowl_radius_m, bowl_depth, tex("coffee"),
                    Eigen::Vector3f(0.9f, 1.0f, 1.1f), "bowl");
    }
  }

  void furniture(Scene& scene) {
    const char* box_textures[] = {"camera",           "page",  "text",   "chelsea",
                                  "astronaut",        "coins", "rocket", "color",
                                  "motorcycle_right", "ihc",   "retina", "hubble_deep_field"};
    for (int k = 0, tries = 0; k < opt_.furniture_count && tries < 60 * (opt_.furniture_count + 1); ++tries) {
      const int kind = k % 4;  // 0 shelf, 1 table, 2 cabinet, 3 stack of boxes
      Eigen::Vector3d size;
      if (kind == 0) size = {uniform(0.8, 1.4), uniform(0.3, 0.45), uniform(1.6, 2.1)};
      if (kind == 1) size = {uniform(0.9, 1.6), uniform(0.6, 0.9), opt_.table_height_m};
      if (kind == 2) size = {uniform(0.6, 1.0), uniform(0.4, 0.6), uniform(0.7, 1.1)};
      if (kind == 3) size = {uniform(0.35, 0.7), uniform(0.35, 0.7), uniform(0.3, 0.6)};
      // Shelves and cabinets against a wall (back to it), tables and boxes anywhere.
      Eigen::Vector2d c;
      double yaw;
      if (kind == 0 || kind == 2 || uniform(0, 1) < 0.3) {
        const int wall = static_cast<int>(uniform(0, 4)) % 4;
        const double off = 0.5 * size.y() + 0.02;
        if (wall == 0)
          c = {uniform(0.5, size_.x() - 0.5), off}, yaw = 0.0;
        else if (wall == 1)
          c = {uniform(0.5, size_.x() - 0.5), size_.y() - off}, yaw = kPi;
        else if (wall == 2)
          c = {off, uniform(0.5, size_.y() - 0.5)}, yaw = -0.5 * kPi;
        else
          c = {size_.x() - off, uniform(0.5, size_.y() - 0.5)}, yaw = 0.5 * kPi;
      } else {
        c = {uniform(0.5, size_.x() - 0.5), uniform(0.5, size_.y() - 0.5)};
        yaw = uniform(-kPi, kPi);
      }
      const double radius = 0.5 * std::hypot(size.x(), size.y());
      if (!freeOfFurniture(c, 0.5 * size.head<2>(), yaw) ||
          clearance(c, 0.5 * size.head<2>(), yaw) < opt_.furniture_clearance_m)
        continue;
      placed_.emplace_back(c, radius);
      ++k;
      ++furniture_placed_;
      if (kind == 1) {
        addTable(scene, c, yaw, size.head<2>(), size.z());
        continue;
      }
      const Eigen::Matrix3d R_r_f = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Transform T_w_f(Eigen::Matrix3d(R_w_r_ * R_r_f), toW({c.x(), c.y(), 0.0}));
      const int front = tex(box_textures[static_cast<int>(uniform(0, 12)) % 12]);
      const int side = tex(kind == 0 ? "page" : "moon");
      const Eigen::Vector3f tint(static_cast<float>(uniform(0.7, 1.0)), static_cast<float>(uniform(0.7, 1.0)),
                                 static_cast<float>(uniform(0.7, 1.0)));
      // Face order +x, −x, +y, −y, top: the front (−y... the side facing the room) is +y here
      // since yaw = 0 puts the back against the y = 0 wall.
      scene.addBox(T_w_f, size, {side, side, front, side, tex("gravel")}, kind == 3 ? size.x() : 1.0, tint,
                   kind == 0 ? "shelf" : (kind == 2 ? "cabinet" : "box"));
      if (kind == 3 && uniform(0, 1) < 0.6) {  // a second box on top
        const Eigen::Vector3d s2(0.8 * size.x(), 0.8 * size.y(), uniform(0.2, 0.4));
        const Transform T_w_f2 =
            T_w_f * Transform(Eigen::Quaterniond(Eigen::AngleAxisd(uniform(-0.4, 0.4), Eigen::Vector3d::UnitZ())),
                              Eigen::Vector3d(0, 0, size.z()));
        scene.addBox(T_w_f2, s2, {tex(box_textures[static_cast<int>(uniform(0, 12)) % 12])}, s2.x(), tint, "box");
      }
    }
  }

  void lights(Scene& scene) {
    std::vector<Eigen::Vector3d> lamps;
    const int nx = std::max(1, static_cast<int>(std::round(size_.x() / opt_.lamp_spacing_m)));
    const int ny = std::max(1, static_cast<int>(std::round(size_.y() / opt_.lamp_spacing_m)));
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        lamps.push_back(toW({(i + 0.5) * size_.x() / nx, (j + 0.5) * size_.y() / ny, size_.z() - 0.05}));
      }
    }
    // Each lamp is also a bright panel on the ceiling (saturates to white in the image).
    for (const Eigen::Vector3d& l : lamps) {
      const Eigen::Vector3d o = R_w_r_.transpose() * (l - p_w_r_) + Eigen::Vector3d(-0.3, 0.3, 0.04);
      scene.addQuad(toW(o), dirW(Eigen::Vector3d::UnitX()), dirW(-Eigen::Vector3d::UnitY()), 0.6, 0.6, tex_blank_, 0.6,
                    0.6, Eigen::Vector3f::Constant(4.0f), "lamp");
    }
    // Normalized so that the total irradiance stays comparable for any room size.
    const double per_lamp = opt_.lamp_intensity * 4.0 / std::max(4, nx * ny);
    scene.setLighting(opt_.ambient_light, per_lamp, opt_.lamp_falloff_m, lamps);
  }

  SceneOptions opt_;
  std::mt19937_64 rng_;
  const std::vector<Eigen::Vector3d>& points_w_;
  const std::vector<Eigen::Vector3d>* view_dirs_w_;
  Eigen::Vector3d up_w_;
  Eigen::Matrix3d R_w_r_;
  Eigen::Vector3d p_w_r_;
  Eigen::Vector3d size_;
  std::vector<Eigen::Vector3d> points_r_;
  std::vector<std::pair<Eigen::Vector2d, double>> placed_;
  std::shared_ptr<TextureLibrary> lib_;
  int tex_ceiling_ = 0;
  int tex_blank_ = 0;
  int tex_bowl_ = 0;  ///< the glazed bowl texture (BowlFinish::glazed)
  bool blank_[4] = {false, false, false, false};
  int furniture_placed_ = 0;
  std::string target_note_;
};

Scene Scene::buildIndoorRoom(const std::vector<Eigen::Vector3d>& trajectory_points_w,
                             const Eigen::Vector3d& gravity_dir_w, const SceneOptions& options, uint64_t seed) {
  return SceneBuilder(trajectory_points_w, nullptr, gravity_dir_w, options, seed).build();
}

Scene Scene::buildIndoorRoom(const std::vector<Transform>& camera_poses_w, const Eigen::Vector3d& gravity_dir_w,
                             const SceneOptions& options, uint64_t seed) {
  std::vector<Eigen::Vector3d> points, dirs;
  points.reserve(camera_poses_w.size());
  dirs.reserve(camera_poses_w.size());
  for (const Transform& T : camera_poses_w) {
    points.push_back(T.translation());
    dirs.push_back(T.rotation() * Eigen::Vector3d::UnitZ());
  }
  return SceneBuilder(points, &dirs, gravity_dir_w, options, seed).build();
}

}  // namespace rgbdvio::sim
