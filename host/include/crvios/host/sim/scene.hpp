// The simulated world: a closed box room (walls, floor, ceiling seen from
// inside) with axis-aligned box objects standing in it, every face carrying
// its own mipmapped texture. Ray casting returns the nearest surface, so
// occlusion and depth order are exact.
#pragma once

#include "crvios/host/sim/texture.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

namespace crvios::sim {

/// One textured rectangle: the plane x[axis] = plane, spanning
/// [u0, u0 + u_len] x [v0, v0 + v_len] along axes (axis+1)%3 and (axis+2)%3.
struct Face {
  int axis = 0;
  float plane = 0;
  float u0 = 0, v0 = 0, u_len = 0, v_len = 0;
  MipTexture texture;
};

struct Hit {
  float t = 0;     ///< distance along the (unit) ray
  int face = -1;
  float u = 0, v = 0;  ///< level-0 texel coordinates on the face
  float cos_incidence = 1;
  int axis = 0;  ///< the face's normal axis (the normal faces the ray's origin)
};

class Scene {
 public:
  /// Room and objects with the procedural texture (deterministic in seed):
  /// dense everywhere, or, with `sparse`, the realistic sparse texture
  /// (the room's floor face its own, every other face the walls').
  static Scene textured(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects,
                        uint64_t seed, double texel_m = 0.004, const RoomTextureOptions* sparse = nullptr);
  /// Same geometry with a uniform albedo on every face (for tests).
  static Scene uniform(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects,
                       float albedo, double texel_m = 0.004);

  /// Paints a disc (a marker) of radius_m around p_w onto the face that
  /// contains p_w (within 1 mm). Returns false when no face contains it.
  bool paint_disc(const Eigen::Vector3d& p_w, double radius_m, float albedo);

  /// Nearest surface hit by the ray o + t d (d unit, o inside the room and
  /// outside every object). False only when o is outside the room.
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit) const;
  /// Same, testing only the listed objects (see objects_in_cone).
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit, const int* candidates,
                 size_t count) const;
  /// Objects that may be seen from o within half_angle (rad) of the unit
  /// axis: a conservative cull by bounding spheres, done once per frame.
  std::vector<int> objects_in_cone(const Eigen::Vector3d& o, const Eigen::Vector3d& axis, double half_angle) const;
  /// Albedo at a hit for a pixel of angular size pixel_angle (rad);
  /// lod_bias (octaves, <= 0 sharper) shifts the mipmap level chosen.
  float shade(const Hit& hit, float pixel_angle, float lod_bias = 0.0f) const;

  const Eigen::AlignedBox3d& room() const { return room_; }
  const std::vector<Eigen::AlignedBox3d>& objects() const { return objects_; }
  double texel_m() const { return texel_m_; }
  size_t face_count() const { return faces_.size(); }

 private:
  Scene(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects, double texel_m);
  void add_faces(const Eigen::AlignedBox3d& box, uint64_t seed, bool procedural, float albedo,
                 const RoomTextureOptions* sparse, bool room);

  Eigen::AlignedBox3d room_;
  std::vector<Eigen::AlignedBox3d> objects_;
  std::vector<Eigen::Vector3f> object_min_, object_max_;
  std::vector<int> all_objects_;
  Eigen::Vector3f room_min_, room_max_;
  double texel_m_ = 0.004;
  std::vector<Face> faces_;  ///< room: 0..5, object b: 6 + 6b .. ; face 2*axis + (max side)
};

/// Places `count` boxes in the room, none closer than `clearance` (m) to any
/// of the path points and none overlapping another: floor-standing crates
/// and cabinets, plus a few panels hung on the walls. Deterministic in seed;
/// may return fewer when the room is crowded.
std::vector<Eigen::AlignedBox3d> place_objects(const Eigen::AlignedBox3d& room,
                                               const std::vector<Eigen::Vector3d>& path, double clearance,
                                               int count, uint64_t seed);

/// The support a rig rests on before take-off (a stand or a crate), as an
/// object: the box from the floor up to below_m under the IMU at p_w_b,
/// reaching front_m ahead of it along the camera's horizontal heading
/// (heading_w, rounded to the nearest room axis: boxes are axis-aligned) and
/// back_m behind it; across the heading from left_m left of the IMU (negative:
/// right of it) to right_m right of it, "right" as in the camera image (the
/// side of cam1).
///
/// Why this shape: in the real V1_01 pair at rest (0.95 m above the floor, the
/// cameras pitched 22 deg down), cam1's rows below about 75 % show a rim and no
/// cam0 corner there matches, while cam0 sees the floor down to its bottom row
/// and the rim only in its bottom-right corner. The rim's disparity, about
/// 700 px, puts it some 7 cm from the lenses: a near edge ahead of the right
/// half of the pair, which the 11 cm baseline moves out of cam0's view. The
/// defaults put the box's top-front edge 8 cm ahead of and 8 cm below the IMU
/// (about 7 and 6 cm from cam1), its left face under the IMU (about 6 cm right
/// of cam0).
///
/// Empty when p_w_b is less than 0.3 m above the floor, or when a point of the
/// path comes within 2 cm of the box (the rig would fly through it).
struct StandGeometry {
  double below_m = 0.08, front_m = 0.08, back_m = 0.30, left_m = 0.0, right_m = 0.30;
};
std::optional<Eigen::AlignedBox3d> start_stand(const Eigen::AlignedBox3d& room, const std::vector<Eigen::Vector3d>& path,
                                               const Eigen::Vector3d& p_w_b, const Eigen::Vector3d& heading_w,
                                               const StandGeometry& geometry);

}  // namespace crvios::sim
