// The window's feature tracks (VINS-Mono's feature manager): for each track
// id, the slot of its first observation in the window (the anchor), its
// observations in consecutive slots, and its inverse depth in the anchor's
// camera frame.
//
// Contiguity: a KLT track is seen in consecutive frames until it is lost,
// so observations[k] is the observation in slot anchor + k. Dropping the
// second newest slot keeps this (its observation is erased and the newest
// slot takes its index); dropping the oldest shifts every anchor down.
#pragma once

#include <crvios/vins/frame_features.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace crvios::vins::backend {

struct Track {
  int anchor = 0;                          ///< slot of observations[0]
  std::vector<FeaturePoint> observations;  ///< slots anchor, anchor + 1, ...
  double inverse_depth = -1.0;             ///< 1 / z in the anchor camera; <= 0: not triangulated
  int last_slot() const { return anchor + static_cast<int>(observations.size()) - 1; }
};

class FeatureTracks {
 public:
  /// Adds the observations of a new frame in slot `slot`; returns how many
  /// were continuations of tracks seen in slot - 1.
  int add_frame(int slot, const FrameFeatures& features);

  /// Mean distance on the normalized plane, over the tracks seen in both
  /// slots a and b, between their observations there; negative when no
  /// track is seen in both.
  double mean_parallax(int slot_a, int slot_b) const;

  /// Removes the observations in slot 0 and shifts every slot down by one.
  /// Tracks anchored in slot 0 that live on are re-anchored in slot 1 (now
  /// 0): their inverse depth is carried over through the camera poses
  /// T_w_c_old (slot 0) and T_w_c_new (slot 1). Tracks seen only in slot 0
  /// are removed.
  void drop_oldest(const Eigen::Isometry3d& T_w_c_old, const Eigen::Isometry3d& T_w_c_new);
  /// Removes the observations in slot `newest - 1` and moves those in slot
  /// `newest` into it.
  void drop_second_newest(int newest);

  /// Linear triangulation (least squares over every observation, in the
  /// anchor frame) of the tracks with at least two observations and no
  /// depth yet; T_w_c[k] is slot k's camera pose, td_s the time offset the
  /// observations are moved to (FeaturePoint::n_at). Depths outside
  /// [min_depth, max_depth] are left untriangulated.
  void triangulate(const std::vector<Eigen::Isometry3d>& T_w_c, double min_depth, double max_depth, double td_s);

  /// The newest observations (slot `slot`) of the tracks in `velocities`
  /// get those image-plane velocities (n, uv per second): the plugin's
  /// central differences once the next frame is tracked.
  void set_velocities(int slot, const std::map<uint64_t, std::pair<Eigen::Vector2d, Eigen::Vector2d>>& velocities);

  /// Sets depths from landmarks in w (after initialization).
  void set_depths_from_points(const std::map<uint64_t, Eigen::Vector3d>& p_w, const std::vector<Eigen::Isometry3d>& T_w_c,
                              double min_depth, double max_depth);

  std::map<uint64_t, Track>& tracks() { return tracks_; }
  const std::map<uint64_t, Track>& tracks() const { return tracks_; }
  void erase(uint64_t id) { tracks_.erase(id); }
  void clear() { tracks_.clear(); }

  /// The observations of slots 0..slot_count-1 as the initializer takes them.
  std::vector<FrameFeatures> frames(int slot_count) const;

 private:
  std::map<uint64_t, Track> tracks_;
};

}  // namespace crvios::vins::backend
