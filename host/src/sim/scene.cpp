#include "crvios/host/sim/scene.hpp"

#include "crvios/host/sim/rng.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace crvios::sim {

namespace {

int texels(double length_m, double texel_m) {
  // Multiple of 64 texels, so the first pyramid levels halve exactly.
  const int n = static_cast<int>(std::ceil(length_m / texel_m));
  return std::max(64, (n + 63) / 64 * 64);
}

}  // namespace

Scene::Scene(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects, double texel_m)
    : room_(room), objects_(objects), texel_m_(texel_m) {
  room_min_ = room.min().cast<float>();
  room_max_ = room.max().cast<float>();
  for (const auto& b : objects) {
    object_min_.push_back(b.min().cast<float>());
    object_max_.push_back(b.max().cast<float>());
    all_objects_.push_back(static_cast<int>(all_objects_.size()));
  }
}

void Scene::add_faces(const Eigen::AlignedBox3d& box, uint64_t seed, bool procedural, float albedo,
                      const RoomTextureOptions* sparse, bool room) {
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const bool floor = room && axis == 2 && side == 0;
      Face f;
      f.axis = axis;
      f.plane = static_cast<float>(side ? box.max()[axis] : box.min()[axis]);
      const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
      f.u0 = static_cast<float>(box.min()[ua]);
      f.v0 = static_cast<float>(box.min()[va]);
      f.u_len = static_cast<float>(box.max()[ua] - box.min()[ua]);
      f.v_len = static_cast<float>(box.max()[va] - box.min()[va]);
      const int w = texels(f.u_len, texel_m_), h = texels(f.v_len, texel_m_);
      const uint64_t face_seed = mix64(seed + faces_.size() * 7919u);
      cv::Mat base = !procedural ? cv::Mat(h, w, CV_8U, cv::Scalar(std::lround(albedo * 255.0f)))
                     : sparse    ? paint_sparse_room_texture(w, h, texel_m_, face_seed, floor ? sparse->floor : sparse->walls)
                                 : paint_room_texture(w, h, texel_m_, face_seed);
      f.texture = MipTexture(base);
      faces_.push_back(std::move(f));
    }
}

Scene Scene::textured(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects,
                      uint64_t seed, double texel_m, const RoomTextureOptions* sparse) {
  Scene s(room, objects, texel_m);
  s.add_faces(room, stream_id(seed, 0x7E27u), true, 0, sparse, true);
  for (const auto& b : objects) s.add_faces(b, stream_id(seed, 0x7E27u), true, 0, sparse, false);
  return s;
}

Scene Scene::uniform(const Eigen::AlignedBox3d& room, const std::vector<Eigen::AlignedBox3d>& objects, float albedo,
                     double texel_m) {
  Scene s(room, objects, texel_m);
  s.add_faces(room, 0, false, albedo, nullptr, true);
  for (const auto& b : objects) s.add_faces(b, 0, false, albedo, nullptr, false);
  return s;
}

bool Scene::paint_disc(const Eigen::Vector3d& p_w, double radius_m, float albedo) {
  for (Face& f : faces_) {
    const int ua = (f.axis + 1) % 3, va = (f.axis + 2) % 3;
    if (std::abs(p_w[f.axis] - f.plane) > 1e-3) continue;
    const double u = p_w[ua] - f.u0, v = p_w[va] - f.v0;
    if (u < 0 || v < 0 || u > f.u_len || v > f.v_len) continue;
    sim::paint_disc(f.texture.base(), u / texel_m_, v / texel_m_, radius_m / texel_m_, albedo);
    f.texture.rebuild();
    return true;
  }
  return false;
}

std::vector<int> Scene::objects_in_cone(const Eigen::Vector3d& o, const Eigen::Vector3d& axis,
                                        double half_angle) const {
  std::vector<int> out;
  for (size_t b = 0; b < objects_.size(); ++b) {
    const Eigen::Vector3d c = objects_[b].center() - o;
    const double r = 0.5 * objects_[b].sizes().norm(), dist = c.norm();
    if (dist <= r) {
      out.push_back(static_cast<int>(b));
      continue;
    }
    const double angle = std::acos(std::clamp(c.dot(axis) / dist, -1.0, 1.0));
    if (angle - std::asin(r / dist) < half_angle) out.push_back(static_cast<int>(b));
  }
  return out;
}

bool Scene::intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit) const {
  return intersect(o, d, hit, all_objects_.data(), all_objects_.size());
}

bool Scene::intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit, const int* candidates,
                      size_t count) const {
  float best = std::numeric_limits<float>::infinity();
  int face = -1;
  for (int a = 0; a < 3; ++a) {
    float t;
    int f;
    if (d[a] > 1e-12f) {
      t = (room_max_[a] - o[a]) / d[a];
      f = 2 * a + 1;
    } else if (d[a] < -1e-12f) {
      t = (room_min_[a] - o[a]) / d[a];
      f = 2 * a;
    } else {
      continue;
    }
    if (t < best) {
      best = t;
      face = f;
    }
  }
  if (face < 0 || best < 0) return false;
  for (size_t j = 0; j < count; ++j) {
    const auto b = static_cast<size_t>(candidates[j]);
    const Eigen::Vector3f& lo = object_min_[b];
    const Eigen::Vector3f& hi = object_max_[b];
    float t_near = -std::numeric_limits<float>::infinity(), t_far = best;
    int near_face = -1;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(d[a]) < 1e-12f) {
        miss = o[a] < lo[a] || o[a] > hi[a];
        continue;
      }
      const float inv = 1.0f / d[a];
      float t1 = (lo[a] - o[a]) * inv, t2 = (hi[a] - o[a]) * inv;
      int f1 = 2 * a;  // entering through the min side when d > 0
      if (t1 > t2) {
        std::swap(t1, t2);
        f1 = 2 * a + 1;
      }
      if (t1 > t_near) {
        t_near = t1;
        near_face = f1;
      }
      t_far = std::min(t_far, t2);
      miss = t_near > t_far;
    }
    if (!miss && near_face >= 0 && t_near > 0 && t_near < best) {
      best = t_near;
      face = 6 + 6 * static_cast<int>(b) + near_face;
    }
  }
  const Face& f = faces_[static_cast<size_t>(face)];
  const int ua = (f.axis + 1) % 3, va = (f.axis + 2) % 3;
  const float inv_texel = static_cast<float>(1.0 / texel_m_);
  hit.t = best;
  hit.face = face;
  hit.u = (o[ua] + best * d[ua] - f.u0) * inv_texel;
  hit.v = (o[va] + best * d[va] - f.v0) * inv_texel;
  hit.cos_incidence = std::max(std::abs(d[f.axis]), 1e-3f);
  hit.axis = f.axis;
  return true;
}

float Scene::shade(const Hit& hit, float pixel_angle, float lod_bias) const {
  // Footprint: the pixel's extent on the surface, geometric-mean-like
  // compromise between its minor (t*angle) and major (t*angle/cos) axes
  // (the major axis alone blurs oblique floors too much, the minor alone
  // lets them alias).
  const float along = hit.t * pixel_angle / static_cast<float>(texel_m_);
  const float lod = fast_log2(along) - 0.7f * fast_log2(hit.cos_incidence) + lod_bias;
  return faces_[static_cast<size_t>(hit.face)].texture.sample(hit.u, hit.v, lod);
}

std::vector<Eigen::AlignedBox3d> place_objects(const Eigen::AlignedBox3d& room,
                                               const std::vector<Eigen::Vector3d>& path, double clearance,
                                               int count, uint64_t seed) {
  Rng rng(stream_id(seed, 0x0B1Eu));
  std::vector<Eigen::AlignedBox3d> out;
  auto free_of_path = [&](const Eigen::AlignedBox3d& b) {
    for (const auto& p : path)
      if (b.exteriorDistance(p) < clearance) return false;
    return true;
  };
  auto free_of_boxes = [&](const Eigen::AlignedBox3d& b) {
    for (const auto& o : out)
      if (o.intersects(b)) return false;
    return true;
  };
  const Eigen::Vector3d lo = room.min(), hi = room.max();
  const int wall_panels = count / 4;
  for (int attempt = 0; attempt < 4000 && static_cast<int>(out.size()) < count; ++attempt) {
    Eigen::AlignedBox3d b;
    if (static_cast<int>(out.size()) < count - wall_panels) {
      // Floor-standing: crates, cabinets, a few pillars.
      const bool tall = rng.uniform() < 0.25;
      const double sx = rng.uniform(0.3, 1.2), sy = rng.uniform(0.3, 1.2);
      const double sz = tall ? rng.uniform(1.5, 2.6) : rng.uniform(0.3, 1.2);
      const double x = rng.uniform(lo.x() + 0.05, hi.x() - 0.05 - sx);
      const double y = rng.uniform(lo.y() + 0.05, hi.y() - 0.05 - sy);
      b = Eigen::AlignedBox3d(Eigen::Vector3d(x, y, lo.z()), Eigen::Vector3d(x + sx, y + sy, lo.z() + sz));
    } else {
      // A panel 4-12 cm proud of a wall: parallax against the wall texture.
      const int wall = static_cast<int>(rng.below(4));
      const int axis = wall / 2;
      const int other = 1 - axis;
      const double depth = rng.uniform(0.04, 0.12), width = rng.uniform(0.5, 1.5), height = rng.uniform(0.4, 1.2);
      const double along = rng.uniform(lo[other] + 0.1, hi[other] - 0.1 - width);
      const double z = rng.uniform(lo.z() + 0.8, std::max(lo.z() + 0.9, hi.z() - 0.3 - height));
      Eigen::Vector3d mn, mx;
      mn[axis] = (wall % 2) ? hi[axis] - depth : lo[axis];
      mx[axis] = mn[axis] + depth;
      mn[other] = along;
      mx[other] = along + width;
      mn.z() = z;
      mx.z() = z + height;
      b = Eigen::AlignedBox3d(mn, mx);
    }
    if (!room.contains(b)) continue;
    if (free_of_path(b) && free_of_boxes(b)) out.push_back(b);
  }
  return out;
}

std::optional<Eigen::AlignedBox3d> start_stand(const Eigen::AlignedBox3d& room, const std::vector<Eigen::Vector3d>& path,
                                               const Eigen::Vector3d& p_w_b, const Eigen::Vector3d& heading_w,
                                               const StandGeometry& g) {
  if (p_w_b.z() - room.min().z() < 0.3) return std::nullopt;
  const int along = std::abs(heading_w.x()) >= std::abs(heading_w.y()) ? 0 : 1;
  const int across = 1 - along;
  const double sign = heading_w[along] >= 0 ? 1.0 : -1.0;
  Eigen::Vector3d lo, hi;
  lo[along] = std::min(p_w_b[along] + sign * g.front_m, p_w_b[along] - sign * g.back_m);
  hi[along] = std::max(p_w_b[along] + sign * g.front_m, p_w_b[along] - sign * g.back_m);
  // The image's right (cam1's side) is heading x up: -y for +x, +x for +y.
  const double right = along == 0 ? -sign : sign;
  lo[across] = std::min(p_w_b[across] - right * g.left_m, p_w_b[across] + right * g.right_m);
  hi[across] = std::max(p_w_b[across] - right * g.left_m, p_w_b[across] + right * g.right_m);
  lo.z() = room.min().z();
  hi.z() = p_w_b.z() - g.below_m;
  const Eigen::AlignedBox3d stand(lo, hi);
  if (!room.contains(stand)) return std::nullopt;
  for (const auto& p : path)
    if (stand.exteriorDistance(p) < 0.02) return std::nullopt;
  return stand;
}

}  // namespace crvios::sim
