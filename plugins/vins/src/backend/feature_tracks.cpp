#include "feature_tracks.hpp"

#include <crvios/common/triangulation/inverse_depth.hpp>

#include <cmath>

namespace crvios::vins::backend {

int FeatureTracks::add_frame(int slot, const FrameFeatures& features) {
  int continued = 0;
  for (const auto& [id, point] : features) {
    auto it = tracks_.find(id);
    if (it != tracks_.end() && it->second.last_slot() == slot - 1) {
      it->second.observations.push_back(point);
      ++continued;
      continue;
    }
    // A new track, or (after a reset) an id whose old track ended: start over.
    Track track;
    track.anchor = slot;
    track.observations.push_back(point);
    tracks_[id] = std::move(track);
  }
  return continued;
}

double FeatureTracks::mean_parallax(int slot_a, int slot_b) const {
  double sum = 0.0;
  int count = 0;
  for (const auto& [id, track] : tracks_) {
    if (track.anchor > slot_a || track.last_slot() < slot_b) continue;
    const Eigen::Vector2d& na = track.observations[static_cast<size_t>(slot_a - track.anchor)].n;
    const Eigen::Vector2d& nb = track.observations[static_cast<size_t>(slot_b - track.anchor)].n;
    sum += (na - nb).norm();
    ++count;
  }
  return count > 0 ? sum / count : -1.0;
}

void FeatureTracks::drop_oldest(const Eigen::Isometry3d& T_w_c_old, const Eigen::Isometry3d& T_w_c_new) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& track = it->second;
    if (track.anchor > 0) {
      --track.anchor;
      ++it;
      continue;
    }
    if (track.observations.size() < 2) {
      it = tracks_.erase(it);
      continue;
    }
    if (track.inverse_depth > 0.0) {
      const Eigen::Vector2d& n_old = track.observations[0].n;
      const Eigen::Vector3d p_c_old = Eigen::Vector3d(n_old.x(), n_old.y(), 1.0) / track.inverse_depth;
      const Eigen::Vector3d p_c_new = T_w_c_new.inverse() * (T_w_c_old * p_c_old);
      // Behind the new anchor (a bad depth): triangulate again later.
      track.inverse_depth = p_c_new.z() > 0.0 ? 1.0 / p_c_new.z() : -1.0;
    }
    track.observations.erase(track.observations.begin());
    ++it;
  }
}

void FeatureTracks::drop_second_newest(int newest) {
  const int dropped = newest - 1;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    Track& track = it->second;
    if (track.anchor == newest) {
      track.anchor = dropped;
    } else if (track.last_slot() >= dropped) {
      const size_t k = static_cast<size_t>(dropped - track.anchor);
      track.observations.erase(track.observations.begin() + static_cast<std::ptrdiff_t>(k));
      if (track.observations.empty()) {
        it = tracks_.erase(it);
        continue;
      }
      // Anchored in the dropped slot: the newest observation becomes the
      // anchor; its depth there is unknown.
      if (track.anchor == dropped) track.inverse_depth = -1.0;
    }
    ++it;
  }
}

namespace {

std::vector<common::BearingObservation> bearings(const Track& track, const std::vector<Eigen::Isometry3d>& T_w_c,
                                                 double td_s) {
  std::vector<common::BearingObservation> out;
  const Eigen::Isometry3d& T_w_a = T_w_c[static_cast<size_t>(track.anchor)];
  for (size_t k = 0; k < track.observations.size(); ++k) {
    const Eigen::Isometry3d T_c_a = T_w_c[static_cast<size_t>(track.anchor) + k].inverse() * T_w_a;
    out.push_back({T_c_a.linear(), T_c_a.translation(), track.observations[k].n_at(td_s)});
  }
  return out;
}

}  // namespace

void FeatureTracks::triangulate(const std::vector<Eigen::Isometry3d>& T_w_c, double min_depth, double max_depth,
                                double td_s) {
  for (auto& [id, track] : tracks_) {
    if (track.inverse_depth > 0.0 || track.observations.size() < 2) continue;
    if (track.last_slot() >= static_cast<int>(T_w_c.size())) continue;
    Eigen::Vector3d p_a;
    if (!common::triangulate_linear(bearings(track, T_w_c, td_s), &p_a)) continue;
    if (std::isfinite(p_a.z()) && p_a.z() >= min_depth && p_a.z() <= max_depth) track.inverse_depth = 1.0 / p_a.z();
  }
}

void FeatureTracks::set_depths_from_points(const std::map<uint64_t, Eigen::Vector3d>& p_w,
                                           const std::vector<Eigen::Isometry3d>& T_w_c, double min_depth,
                                           double max_depth) {
  for (auto& [id, track] : tracks_) {
    track.inverse_depth = -1.0;
    const auto it = p_w.find(id);
    if (it == p_w.end()) continue;
    const double z = (T_w_c[static_cast<size_t>(track.anchor)].inverse() * it->second).z();
    if (std::isfinite(z) && z >= min_depth && z <= max_depth) track.inverse_depth = 1.0 / z;
  }
}

void FeatureTracks::set_velocities(int slot,
                                   const std::map<uint64_t, std::pair<Eigen::Vector2d, Eigen::Vector2d>>& velocities) {
  for (const auto& [id, v] : velocities) {
    const auto it = tracks_.find(id);
    if (it == tracks_.end() || it->second.last_slot() != slot) continue;
    it->second.observations.back().n_velocity = v.first;
    it->second.observations.back().uv_velocity = v.second;
  }
}

std::vector<FrameFeatures> FeatureTracks::frames(int slot_count) const {
  std::vector<FrameFeatures> out(static_cast<size_t>(slot_count));
  for (const auto& [id, track] : tracks_) {
    for (size_t k = 0; k < track.observations.size(); ++k) {
      const int slot = track.anchor + static_cast<int>(k);
      if (slot < slot_count) out[static_cast<size_t>(slot)][id] = track.observations[k];
    }
  }
  return out;
}

}  // namespace crvios::vins::backend
