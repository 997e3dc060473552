// The simulator's indoor scene: textured planar rectangles (walls, floor, ceiling, furniture
// boxes, posters) and a bowl (a spherical cap) on a table as the target object of known pose.
#pragma once

#include <rgbdvio/geometry/transform.h>
#include <rgbdvio/sim/texture.h>

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rgbdvio::sim {

/// How buildIndoorRoom() lays out the room. Distances in metres.
struct SceneOptions {
  /// Folder with the photographs (see TextureLibrary::resolveDirectory: this, else
  /// $RGBDVIO_TEXTURE_DIR, else /usr/local/share/rgbdvio/textures).
  std::string texture_dir;
  bool use_photographs = true;  ///< false: procedural textures only
  int texture_max_size = 512;   ///< photographs are resized to at most this (power of two) per side

  double floor_below_m = 1.3;    ///< floor this far below the lowest trajectory point
  double ceiling_above_m = 1.2;  ///< ceiling this far above the highest one
  /// Walls beyond the trajectory's bounding box along its principal horizontal axis (each side)
  /// and across it. From every point one of the two "long" walls is then at least
  /// wall_margin_long_m + half the trajectory's extent away: beyond the 5 m depth range.
  double wall_margin_long_m = 4.5;
  double wall_margin_short_m = 2.5;
  double wall_margin_jitter_m = 0.5;  ///< uniform random change of each margin (seeded)

  int furniture_count = 12;            ///< tables, shelves, cabinets and boxes
  double furniture_clearance_m = 0.4;  ///< horizontal distance kept free around the trajectory
  int posters_per_wall = 3;            ///< photographs hung on the textured walls
  /// Feature-poor regions: this many of the four walls are plain paint (no posters), 0–4.
  int blank_walls = 0;
  bool blank_ceiling = false;  ///< ceiling plain paint instead of panels

  double target_distance_min_m = 0.9;  ///< horizontal distance from the viewpoint to the bowl
  double target_distance_max_m = 2.0;
  double bowl_radius_m = 0.13;  ///< sphere radius of the bowl (its rim radius is a bit smaller)
  double table_height_m = 0.75;
  /// The bowl's look: `photograph` (the "coffee" photograph, the default) or `glazed`, a plain
  /// glazed ceramic bowl with a coloured band below the rim (makeGlazedBowlTexture), which an
  /// object detector trained on photographs reads as a bowl from every side. Not part of the
  /// YAML configuration; `glazed` adds one texture to the library.
  enum class BowlFinish { photograph, glazed };
  BowlFinish bowl_finish = BowlFinish::photograph;

  double ambient_light = 0.45;    ///< irradiance everywhere
  double lamp_intensity = 0.75;   ///< per ceiling lamp, at the lamp's falloff distance
  double lamp_spacing_m = 3.0;    ///< ceiling lamps on a grid of this spacing
  double lamp_falloff_m = 2.5;    ///< irradiance ∝ cosθ / (1 + (d / falloff)²)
  double lightmap_cell_m = 0.25;  ///< resolution of the baked per-surface lighting

  void validate() const;
};

/// The object the estimator can be asked to find, in W. Its frame O has its origin at the
/// bottom of the bowl (where it touches the table) and z_O = up; center_w is the centre of its
/// bounding cylinder (radius_m = rim radius, height_m = bowl depth).
struct TargetObject {
  std::string name;
  Transform T_w_o;
  Eigen::Vector3d center_w = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  double height_m = 0.0;
};

/// One renderable surface.
/// quad: p_w = origin_w + u·axis_u_w + v·axis_v_w, u ∈ [0, size_u_m], v ∈ [0, size_v_m], with
///   orthonormal axes and normal_w = axis_u_w × axis_v_w (the side the lighting is baked for).
///   Texel coordinates (level 0): s = u / tile_u_m · width, t = v / tile_v_m · height (wrapped),
///   so axis_v_w points "down the image" of a texture.
/// bowl: the part of the sphere |p_w − origin_w| = size_u_m with (p_w − origin_w)·normal_w ≤
///   size_v_m (normal_w = up): a bowl open at the top, seen from inside and outside.
struct ScenePrimitive {
  enum class Kind { quad, bowl };
  Kind kind = Kind::quad;
  Eigen::Vector3d origin_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u_w = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_v_w = Eigen::Vector3d::UnitY();
  Eigen::Vector3d normal_w = Eigen::Vector3d::UnitZ();
  double size_u_m = 1.0;
  double size_v_m = 1.0;
  int texture = 0;
  double tile_u_m = 1.0;
  double tile_v_m = 1.0;
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();  ///< BGR multiplier of the texture
  std::string label;                               ///< "wall", "floor", "table", "poster", ...
  /// Baked irradiance on a light_nu × light_nv grid over [0, size_u] × [0, size_v] (quads).
  int light_nu = 0;
  int light_nv = 0;
  std::vector<float> lightmap;

  /// Level-0 texel coordinates (s, t) of a point on the surface.
  Eigen::Vector2d textureCoords(const Eigen::Vector3d& p_w, int texture_width, int texture_height) const;
  /// Baked irradiance at surface coordinates (u, v) of a quad (bilinear); 1 when not baked.
  float lightAt(float u, float v) const {
    if (lightmap.empty()) return 1.0f;
    const float x = std::min(std::max(u / static_cast<float>(size_u_m), 0.0f), 1.0f) * static_cast<float>(light_nu - 1);
    const float y = std::min(std::max(v / static_cast<float>(size_v_m), 0.0f), 1.0f) * static_cast<float>(light_nv - 1);
    const int x0 = std::min(static_cast<int>(x), light_nu - 2);
    const int y0 = std::min(static_cast<int>(y), light_nv - 2);
    const float ax = x - static_cast<float>(x0);
    const float ay = y - static_cast<float>(y0);
    const float* row0 = lightmap.data() + y0 * light_nu + x0;
    const float* row1 = row0 + light_nu;
    return (1 - ay) * ((1 - ax) * row0[0] + ax * row0[1]) + ay * ((1 - ax) * row1[0] + ax * row1[1]);
  }
};

/// An object moving through the scene (a person or a box carried across the view): primitives
/// [first_primitive, first_primitive + num_primitives) of the scene, stored where the object is
/// at t_start_s, translated by velocity_w · (t − t_start_s) while t_start_s ≤ t ≤ t_end_s and
/// absent otherwise. The renderer places them at each row's time; raycast() ignores the motion.
struct SceneMover {
  size_t first_primitive = 0;
  size_t num_primitives = 0;
  Eigen::Vector3d velocity_w = Eigen::Vector3d::Zero();
  double t_start_s = 0.0;
  double t_end_s = 0.0;
};

/// Result of a ray cast against the scene.
struct SceneHit {
  bool hit = false;
  double t = 0.0;  ///< p_w = origin + t · direction
  int primitive = -1;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
};

class Scene {
 public:
  explicit Scene(std::shared_ptr<const TextureLibrary> textures,
                 const Eigen::Vector3d& up_w = Eigen::Vector3d::UnitZ());

  /// Builds a room around the trajectory: walls, floor, ceiling, furniture-like boxes, and a
  /// target object (a bowl on a table) whose pose is known. gravity_dir_w: unit vector of
  /// gravity in W. With positions only, the bowl is put ahead of the first point, in the
  /// direction the trajectory first moves (a guess of where the camera looks); the overload
  /// below, given camera poses, puts it in the view of one of the first poses.
  static Scene buildIndoorRoom(const std::vector<Eigen::Vector3d>& trajectory_points_w,
                               const Eigen::Vector3d& gravity_dir_w, const SceneOptions& options, uint64_t seed);
  /// Same room, with the bowl placed within 20° of the optical axis (z_C) of one of the first
  /// camera poses T_w_c (the earliest that admits a table clear of the trajectory).
  static Scene buildIndoorRoom(const std::vector<Transform>& camera_poses_w, const Eigen::Vector3d& gravity_dir_w,
                               const SceneOptions& options, uint64_t seed);

  // ---- construction by hand (tests, custom scenes) ----
  /// Adds a quad (axes are orthonormalized: axis_v_w is made orthogonal to axis_u_w).
  int addQuad(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& axis_u_w, const Eigen::Vector3d& axis_v_w,
              double size_u_m, double size_v_m, int texture, double tile_u_m, double tile_v_m,
              const Eigen::Vector3f& tint = Eigen::Vector3f::Ones(), const std::string& label = "quad");
  /// Adds the 5 (or 6) outward faces of a box of size (x, y, z) whose frame has its origin at the
  /// centre of the bottom face and z up; `textures` per face: +x, −x, +y, −y, top (, bottom).
  void addBox(const Transform& T_w_box, const Eigen::Vector3d& size_m, const std::vector<int>& textures, double tile_m,
              const Eigen::Vector3f& tint, const std::string& label, bool with_bottom = false);
  /// Adds a bowl with its bottom at bottom_w, opening along up_w(), and makes it the target.
  int addBowl(const Eigen::Vector3d& bottom_w, double sphere_radius_m, double depth_m, int texture,
              const Eigen::Vector3f& tint, const std::string& name = "bowl");
  void setTarget(const TargetObject& target) { target_ = target; }
  /// Makes the primitives added since `first_primitive` a moving object (SceneMover). Throws
  /// InputError for an empty range, a time span that is not t_start < t_end, or an overlap.
  void addMover(size_t first_primitive, const Eigen::Vector3d& velocity_w, double t_start_s, double t_end_s);
  /// Lamps for the baked lighting; bakeLighting() must run after the last primitive is added.
  void setLighting(double ambient, double lamp_intensity, double lamp_falloff_m, std::vector<Eigen::Vector3d> lamps_w);
  void bakeLighting(double cell_m = 0.25);

  // ---- queries ----
  const TargetObject& target() const { return target_; }
  const std::vector<SceneMover>& movers() const { return movers_; }
  /// The mover primitive k belongs to, or nullptr for the static scene.
  const SceneMover* moverOf(size_t k) const;
  const std::vector<ScenePrimitive>& primitives() const { return primitives_; }
  const TextureLibrary& textures() const { return *textures_; }
  /// Which textures are photographs and which procedural (for the dataset's metadata).
  std::string textureDescription() const { return textures_->description(); }
  const Eigen::Vector3d& up() const { return up_w_; }
  /// Irradiance at a point with normal n_w (ambient + lamps, no shadows).
  double irradiance(const Eigen::Vector3d& p_w, const Eigen::Vector3d& n_w) const;
  /// Brute-force ray cast against every primitive (reference for tests; the renderer is faster).
  SceneHit raycast(const Eigen::Vector3d& origin_w, const Eigen::Vector3d& direction_w, double t_min = 1e-6) const;
  /// The room's axis-aligned extent in its own frame (x along the principal axis, z up, floor at
  /// z = 0) and that frame in W; identity/zero for hand-built scenes.
  const Transform& T_w_room() const { return T_w_room_; }
  const Eigen::Vector3d& roomSize() const { return room_size_; }
  /// One line per parameter of the layout (for the dataset's metadata).
  std::string summary() const;

 private:
  std::shared_ptr<const TextureLibrary> textures_;
  Eigen::Vector3d up_w_;
  std::vector<ScenePrimitive> primitives_;
  std::vector<SceneMover> movers_;
  TargetObject target_;
  double ambient_ = 1.0;
  double lamp_intensity_ = 0.0;
  double lamp_falloff_m_ = 2.5;
  std::vector<Eigen::Vector3d> lamps_w_;
  Transform T_w_room_;
  Eigen::Vector3d room_size_ = Eigen::Vector3d::Zero();
  std::string summary_;

  friend class SceneBuilder;
};

/// Intersection of the ray o + t·d (t > t_min) with one primitive; t and the hit are written on
/// success.
bool intersectPrimitive(const ScenePrimitive& prim, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                        double* t);

}  // namespace rgbdvio::sim
