// The incremental SfM of the initialization window (VINS-Mono's
// GlobalSFM::construct, in the order of Sec. V-A).
#include "sfm.hpp"

#include <set>
#include <sstream>

namespace crvios::vins::init {

namespace {

// Triangulates every track not yet triangulated that the solved cameras now
// see from a wide enough angle.
void triangulate_new_tracks(const std::vector<const FrameFeatures*>& frames,
                            const std::vector<std::optional<CameraFromC0>>& cameras, double min_ray_angle_rad,
                            std::map<uint64_t, Eigen::Vector3d>& p_c0) {
  std::set<uint64_t> candidates;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (!cameras[k]) continue;
    for (const auto& entry : *frames[k]) {
      if (!p_c0.count(entry.first)) candidates.insert(entry.first);
    }
  }
  for (const uint64_t id : candidates) {
    if (const auto p = triangulate_track(id, frames, cameras, min_ray_angle_rad)) p_c0[id] = *p;
  }
}

}  // namespace

std::optional<SfmSolution> solve_sfm(const std::vector<const FrameFeatures*>& frames, const InitOptions& options,
                                     std::string& reason) {
  const std::size_t count = frames.size(), newest = count - 1;
  const std::optional<ReferencePair> pair = find_reference_pair(frames, options, reason);
  if (!pair) return std::nullopt;
  const std::size_t l = pair->reference;

  std::vector<std::optional<CameraFromC0>> cameras(count);
  cameras[l] = CameraFromC0{};
  cameras[newest] = CameraFromC0{pair->R_cn_cl, pair->t_cn_cl};
  std::map<uint64_t, Eigen::Vector3d> p_c0;
  triangulate_new_tracks(frames, cameras, options.min_triangulation_angle, p_c0);

  // Forwards from l towards the newest frame, then backwards from l to the
  // oldest; each frame starts from its solved neighbour, whose pose is close.
  std::vector<std::pair<std::size_t, std::size_t>> order;  // (frame, neighbour)
  for (std::size_t k = l + 1; k < newest; ++k) order.emplace_back(k, k - 1);
  for (std::size_t k = l; k-- > 0;) order.emplace_back(k, k + 1);
  for (const auto& [k, neighbour] : order) {
    cameras[k] = solve_pnp(*frames[k], k, p_c0, *cameras[neighbour], options, reason);
    if (!cameras[k]) return std::nullopt;
    triangulate_new_tracks(frames, cameras, options.min_triangulation_angle, p_c0);
  }

  std::vector<CameraFromC0> solved(count);
  for (std::size_t k = 0; k < count; ++k) solved[k] = *cameras[k];
  const std::optional<double> rms = bundle_adjust(frames, l, solved, p_c0, options.ba_max_iterations);
  std::ostringstream out;
  if (!rms) {
    reason = "sfm: bundle adjustment failed";
    return std::nullopt;
  }
  if (*rms > options.max_sfm_reprojection_rms) {
    out << "sfm: reprojection rms " << *rms * 460.0 << " px at f = 460 after the bundle adjustment";
    reason = out.str();
    return std::nullopt;
  }

  SfmSolution solution;
  solution.reference = l;
  solution.reprojection_rms = *rms;
  solution.p_c0_landmarks = std::move(p_c0);
  for (const CameraFromC0& camera : solved) {
    solution.q_c0_c.emplace_back(Eigen::Quaterniond(camera.R_c_c0.transpose()).normalized());
    solution.p_c0_c.push_back(-camera.R_c_c0.transpose() * camera.t_c_c0);
  }
  return solution;
}

}  // namespace crvios::vins::init
