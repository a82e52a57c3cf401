#include "crvios/okvis/estimator.hpp"

#include "backend/window.hpp"
#include "init/in_motion_start.hpp"

#include <crvios/optimization/motion_only.hpp>

#include <crvios/common/geometry/cv_pose.hpp>
#include <crvios/core/geometry/so3.hpp>
#include <crvios/core/time/cpu_clock.hpp>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace crvios::okvis {

using backend::Frame;
using backend::Landmark;

namespace {

/// What a camera not detected in a frame holds: no keypoints.
ImageFeatures no_features() {
  ImageFeatures none;
  none.descriptors = cv::Mat(0, kDescriptorBytes, CV_8U);
  return none;
}

}  // namespace

/// A tracked frame whose back-end work waits (track, solve_pending).
struct TrackedFrame {
  FrameReport rep;
  common::NavState predicted, prev_state, pose;
  bool with_cam1 = true;
  cv::Mat cam1;  ///< kept only when a restart could need cam1's features
};

struct Estimator::Impl {
  EstimatorOptions options;
  backend::Rig rig;
  Eigen::Isometry3d T_i_c_calibrated[2];  ///< as given; the extrinsic prior's centre
  Eigen::Isometry3d T_c1_c0;  ///< from the current extrinsic estimates
  Detector detector;
  common::StaticInitializer static_init;
  std::unique_ptr<init::InMotionStart> in_motion;  ///< until the first start
  std::vector<common::ImuMeasurement> imu;
  backend::Window window;
  bool initialized = false;
  std::optional<common::NavState> warm;  ///< initialize_from's state, not started from yet
  common::StartSigmas warm_sigmas;
  int weak_frames = 0;  ///< consecutive frames with too few matched landmarks
  Eigen::Vector3d g_w;
  std::optional<TrackedFrame> pending;
  bool split = false;  ///< track() computes the front-end's pose

  Impl(const EstimatorOptions& o, const core::CameraModel& cam0, const core::CameraModel& cam1,
       const Eigen::Isometry3d& T_i_c0, const Eigen::Isometry3d& T_i_c1)
      : options(o), detector(o.detector), static_init(o.init), g_w(0.0, 0.0, -o.gravity) {
    rig.cam[0] = std::make_shared<core::CameraModel>(cam0);
    rig.cam[1] = std::make_shared<core::CameraModel>(cam1);
    T_i_c_calibrated[0] = T_i_c0;
    T_i_c_calibrated[1] = T_i_c1;
    restore_calibration();
    if (o.dynamic_init) {
      optimization::DynamicInitOptions d = o.dynamic;
      d.noise = o.imu_noise;
      d.gravity = o.gravity;
      d.focal_px = cam0.focal();
      in_motion = std::make_unique<init::InMotionStart>(d, o.init_tracker, cam0, cam1, T_i_c0, T_i_c1);
    }
  }

  /// The extrinsic blocks back at the given calibration.
  void restore_calibration() {
    for (int c = 0; c < 2; ++c) {
      const Eigen::Isometry3d& T = T_i_c_calibrated[c];
      optimization::set_pose(rig.T_i_c[c].data(), T.translation(), Eigen::Quaterniond(T.linear()));
    }
    extrinsics_moved();
  }

  /// After the extrinsic blocks changed: everything derived from them.
  void extrinsics_moved() {
    rig.sync();
    T_c1_c0 = rig.T_i_c_iso[1].inverse() * rig.T_i_c_iso[0];
  }

  /// Samples before t_ns are no longer needed, but the one just before it
  /// (interpolation at the frame time).
  void trim_imu(int64_t t_ns) {
    auto cut = std::find_if(imu.begin(), imu.end(), [&](const auto& m) { return m.t_ns >= t_ns; });
    if (cut != imu.begin()) cut = std::prev(cut);
    imu.erase(imu.begin(), cut);
  }

  Eigen::Isometry3d T_w_c(const Frame& f, int cam) const { return f.T_w_i() * rig.T_i_c_iso[cam]; }

  /// New landmarks from the stereo pairs of keypoints that have none.
  int add_stereo_landmarks(Frame& f) {
    const std::vector<StereoMatch> pairs =
        match_stereo(f.images[0], f.images[1], *rig.cam[0], *rig.cam[1], T_c1_c0, options.stereo);
    const Eigen::Isometry3d T_w_c0 = T_w_c(f, 0);
    for (const StereoMatch& m : pairs) {
      auto lm = std::make_unique<Landmark>();
      lm->id = window.next_landmark_id++;
      Eigen::Map<Eigen::Vector3d>(lm->p_w.data()) = T_w_c0 * m.p_c0;
      window.add_observation(*lm, f, 0, m.i0, options.sigma_px);
      window.add_observation(*lm, f, 1, m.i1, options.sigma_px);
      window.landmarks.emplace(lm->id, std::move(lm));
    }
    return static_cast<int>(pairs.size());
  }

  /// The warm state carried to frame time t_ns by the IMU (as is at its own
  /// time); nullopt while the samples do not reach t_ns yet.
  std::optional<common::NavState> warm_state_at(int64_t t_ns) const {
    common::NavState out = *warm;
    if (t_ns == warm->t_ns) return out;
    try {
      const optimization::ImuPreintegration pre =
          optimization::preintegrate(imu, warm->t_ns, t_ns, options.imu_noise, optimization::ImuBias{warm->b_g, warm->b_a});
      const common::ImuKinematics k = pre.predict({warm->q_w_i, warm->p_w_i, warm->v_w_i}, {warm->b_g, warm->b_a}, g_w);
      out.t_ns = t_ns;
      out.q_w_i = k.q_w_i;
      out.p_w_i = k.p_w_i;
      out.v_w_i = k.v_w_i;
      return out;
    } catch (const std::invalid_argument&) {
      return std::nullopt;
    }
  }

  void start(const common::NavState& s, std::array<ImageFeatures, 2> images, double sigma_tilt, double sigma_v,
             FrameReport& rep, double sigma_bg = 0.01, double sigma_ba = 0.1) {
    window.clear();
    auto f = std::make_unique<Frame>();
    f->set_nav_state(s);
    f->keyframe = true;
    f->images = std::move(images);
    window.frames.push_back(std::move(f));
    window.priors.push_back(backend::initial_prior(window.newest(), sigma_tilt, sigma_v, sigma_bg, sigma_ba));
    if (options.estimate_extrinsics) {
      // A restart also restarts the calibration: an extrinsic estimate may
      // be what failed.
      restore_calibration();
      window.priors.push_back(
          backend::extrinsic_prior(rig, options.extrinsic_sigma_rot_rad, options.extrinsic_sigma_trans_m));
    }
    rep.stereo_matched = add_stereo_landmarks(window.newest());
    rep.keyframe = true;
    initialized = true;
    weak_frames = 0;
  }

  /// Landmarks predicted in camera `cam` of frame f.
  std::vector<ProjectedLandmark> predictions(const Frame& f, int cam) const {
    const Eigen::Isometry3d T_c_w = T_w_c(f, cam).inverse();
    const core::CameraModel& model = *rig.cam[cam];
    std::vector<ProjectedLandmark> out;
    for (const auto& [id, lm] : window.landmarks) {
      const Eigen::Vector3d p_c = T_c_w * Eigen::Map<const Eigen::Vector3d>(lm->p_w.data());
      if (p_c.z() < options.stereo.min_depth) continue;
      const Eigen::Vector2d uv = model.project(p_c);
      if (!model.in_image(uv)) continue;
      ProjectedLandmark p{id, uv, {lm->first_descriptor.ptr<uint8_t>()}};
      if (lm->last_descriptor.data != lm->first_descriptor.data) p.descriptors.push_back(lm->last_descriptor.ptr<uint8_t>());
      out.push_back(std::move(p));
    }
    return out;
  }

  /// 3D-2D RANSAC on the cam0 matches. Unlinks the outliers and returns
  /// the RANSAC pose T_c0_w, none when there are too few matches or
  /// inliers (the matches are then left as they are).
  std::optional<Eigen::Isometry3d> reject_outliers(Frame& f) {
    ImageFeatures& f0 = f.images[0];
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    std::vector<int> index;
    for (size_t k = 0; k < f0.keypoints.size(); ++k) {
      if (f0.landmark[k] == 0) continue;
      const std::array<double, 3>& p = window.landmarks.at(f0.landmark[k])->p_w;
      const Eigen::Vector2d x = rig.cam[0]->pixel_to_normalized(f0.keypoints[k].uv);
      object.emplace_back(p[0], p[1], p[2]);
      image.emplace_back(x.x(), x.y());
      index.push_back(static_cast<int>(k));
    }
    if (object.size() < 8) return std::nullopt;
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    const bool ok = cv::solvePnPRansac(object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                                       100, static_cast<float>(options.ransac_px / rig.cam[0]->focal()), 0.99,
                                       inliers, cv::SOLVEPNP_AP3P);
    if (!ok || inliers.size() < std::max<size_t>(6, object.size() * 3 / 10)) return std::nullopt;
    std::vector<char> keep(object.size(), 0);
    for (int i : inliers) keep[static_cast<size_t>(i)] = 1;
    for (size_t i = 0; i < object.size(); ++i)
      if (!keep[i]) f0.landmark[static_cast<size_t>(index[i])] = 0;
    return common::isometry_from_rvec_tvec(rvec, tvec);
  }

  /// The front-end's pose of a frame whose solve waits (crvios.pose_first/1):
  /// the shared motion-only step from the RANSAC pose on the RANSAC
  /// inliers' cam0 reprojection (sigma_px, Huber at the RANSAC threshold),
  /// under the IMU prior.
  std::optional<common::NavState> front_end_pose(const Frame& f, const common::NavState& previous,
                                                 const common::NavState& predicted,
                                                 const optimization::ImuPreintegration& imu,
                                                 const Eigen::Isometry3d& T_c0_w) const {
    const ImageFeatures& f0 = f.images[0];
    optimization::MotionOnlyMatches m;
    m.T_i_c = rig.T_i_c_iso[0];
    for (size_t k = 0; k < f0.keypoints.size(); ++k) {
      if (f0.landmark[k] == 0) continue;
      m.p_w.push_back(Eigen::Map<const Eigen::Vector3d>(window.landmarks.at(f0.landmark[k])->p_w.data()));
      m.xy.push_back(rig.cam[0]->pixel_to_normalized(f0.keypoints[k].uv));
    }
    optimization::MotionOnlyOptions o;
    o.sigma = options.sigma_px / rig.cam[0]->focal();
    o.huber = options.ransac_px / rig.cam[0]->focal();
    o.min_depth = options.stereo.min_depth;
    const Eigen::Matrix<double, 6, 6> prior =
        optimization::motion_only_prior(imu, previous.q_w_i.toRotationMatrix(), o);
    return optimization::motion_only_pose(predicted, prior, T_c0_w.inverse() * m.T_i_c.inverse(), m, o);
  }

  /// The cam1 matches checked against the cam0 RANSAC pose; unlinks those
  /// off by more than twice the RANSAC threshold.
  void reject_cam1_outliers(Frame& f, const Eigen::Isometry3d& T_c0_w) {
    const Eigen::Isometry3d T_c1_w = T_c1_c0 * T_c0_w;
    ImageFeatures& f1 = f.images[1];
    const double limit = 2.0 * options.ransac_px;
    for (size_t k = 0; k < f1.keypoints.size(); ++k) {
      if (f1.landmark[k] == 0) continue;
      const Eigen::Vector3d p_c = T_c1_w * Eigen::Map<const Eigen::Vector3d>(window.landmarks.at(f1.landmark[k])->p_w.data());
      if (p_c.z() < options.stereo.min_depth || (rig.cam[1]->project(p_c) - f1.keypoints[k].uv).norm() > limit)
        f1.landmark[k] = 0;
    }
  }

  /// cam1's keypoints of frame f matched to the window's landmarks, checked
  /// and linked: for a frame whose cam1 is detected only once it turned out
  /// a keyframe (stereo_every_frame off).
  void match_cam1(Frame& f, const std::optional<Eigen::Isometry3d>& T_c0_w) {
    match_by_projection(predictions(f, 1), options.projection, f.images[1]);
    if (T_c0_w) reject_cam1_outliers(f, *T_c0_w);
    link_observations(f, 1);
  }

  /// OKVIS's keyframe test: the convex hull of the keypoints matched to
  /// landmarks that a keyframe sees, against all keypoints' hull, and the
  /// share of keypoints so matched. Landmarks only recent frames made do not
  /// count: they would keep the overlap high while the keyframes fall behind.
  bool needs_keyframe(const ImageFeatures& f0) const {
    std::vector<cv::Point2f> all, matched;
    for (size_t k = 0; k < f0.keypoints.size(); ++k) {
      const cv::Point2f p(static_cast<float>(f0.keypoints[k].uv.x()), static_cast<float>(f0.keypoints[k].uv.y()));
      all.push_back(p);
      if (f0.landmark[k] == 0) continue;
      const Landmark& lm = *window.landmarks.at(f0.landmark[k]);
      if (std::any_of(lm.observations.begin(), lm.observations.end(), [](const auto& o) { return o.frame->keyframe; }))
        matched.push_back(p);
    }
    if (all.size() < 3) return true;
    if (matched.size() < 3) return true;
    std::vector<cv::Point2f> hull_all, hull_matched;
    cv::convexHull(all, hull_all);
    cv::convexHull(matched, hull_matched);
    const double area_all = cv::contourArea(hull_all);
    const double area_ratio = area_all > 0.0 ? cv::contourArea(hull_matched) / area_all : 0.0;
    const double match_ratio = static_cast<double>(matched.size()) / static_cast<double>(all.size());
    return area_ratio < options.keyframe_area_ratio || match_ratio < options.keyframe_match_ratio;
  }

  void link_observations(Frame& f, int cam) {
    ImageFeatures& img = f.images[static_cast<size_t>(cam)];
    for (size_t k = 0; k < img.keypoints.size(); ++k) {
      if (img.landmark[k] == 0) continue;
      const uint64_t id = img.landmark[k];
      window.add_observation(*window.landmarks.at(id), f, cam, static_cast<int>(k), options.sigma_px);
    }
  }

  /// Marginalizes what leaves the window: the oldest IMU-window frame while
  /// there are more than imu_window, then the oldest keyframe while there
  /// are more than keyframe_window.
  void slide() {
    while (window.imu_frame_count() > options.imu_window) {
      auto it = std::find_if(window.frames.begin(), window.frames.end(), [](const auto& f) { return f->has_speed_bias; });
      Frame* f = it->get();
      backend::Departure d;
      d.speed_biases.push_back(f);
      if (!f->keyframe) {
        // OKVIS: a frame that is not a keyframe loses its landmark
        // observations; only its IMU link goes into the prior.
        window.drop_observations(f);
        d.poses.push_back(f);
      }
      backend::marginalize(window, rig, d, options.cauchy_scale, g_w);
      f->has_speed_bias = false;
      if (std::next(it) != window.frames.end()) (*std::next(it))->imu_from_prev.reset();
      if (!f->keyframe) window.frames.erase(it);
    }
    while (window.keyframe_count() > options.keyframe_window) {
      auto it = std::find_if(window.frames.begin(), window.frames.end(), [](const auto& f) { return f->keyframe; });
      Frame* k = it->get();
      backend::Departure d;
      d.poses.push_back(k);
      if (k->has_speed_bias) d.speed_biases.push_back(k);
      // Landmarks still seen by the recent frames stay (the keyframe's
      // observations of them are dropped); the others go with it.
      for (auto& [id, lm] : window.landmarks) {
        if (!lm->observed_by(k)) continue;
        const bool recent = std::any_of(lm->observations.begin(), lm->observations.end(), [&](const auto& o) {
          return o.frame != k && o.frame->has_speed_bias;
        });
        if (lm->active() && !recent) {
          d.landmarks.push_back(lm.get());
          continue;
        }
        for (size_t j = lm->observations.size(); j-- > 0;)
          if (lm->observations[j].frame == k) window.drop_observation(*lm, j);
      }
      backend::marginalize(window, rig, d, options.cauchy_scale, g_w);
      for (Landmark* lm : d.landmarks) {
        while (!lm->observations.empty()) window.drop_observation(*lm, lm->observations.size() - 1);
      }
      window.erase_empty_landmarks();
      if (std::next(it) != window.frames.end() && k->has_speed_bias) (*std::next(it))->imu_from_prev.reset();
      window.frames.erase(it);
    }
  }

  std::string failure(const common::NavState& s, const common::NavState& predicted) const {
    const bool finite = s.p_w_i.allFinite() && s.q_w_i.coeffs().allFinite() && s.v_w_i.allFinite() &&
                        s.b_g.allFinite() && s.b_a.allFinite();
    if (!finite) return "non-finite state";
    if (s.b_g.norm() > 1.0) return "gyro bias above 1 rad/s";
    if (s.b_a.norm() > 3.0) return "accelerometer bias above 3 m/s^2";
    if ((s.p_w_i - predicted.p_w_i).norm() > 1.0) return "solve moved the newest frame > 1 m from the IMU prediction";
    if (weak_frames >= options.min_tracked_frames) return "too few landmarks matched";
    for (int c = 0; c < 2; ++c) {
      const Eigen::Isometry3d d = T_i_c_calibrated[c].inverse() * rig.T_i_c_iso[c];
      if (!d.matrix().allFinite() || d.translation().norm() > options.extrinsic_max_trans_m ||
          Eigen::AngleAxisd(d.linear()).angle() > options.extrinsic_max_rot_rad)
        return "extrinsic estimate of cam" + std::to_string(c) + " far from the calibration";
    }
    return "";
  }
};

Estimator::Estimator(const EstimatorOptions& options, const core::CameraModel& cam0, const core::CameraModel& cam1,
                     const Eigen::Isometry3d& T_i_c0, const Eigen::Isometry3d& T_i_c1) {
  if (options.keyframe_window < 1 || options.imu_window < 2 || options.max_iterations < 1) {
    throw std::invalid_argument("okvis: keyframe_window must be >= 1, imu_window >= 2, max_iterations >= 1; got " +
                                std::to_string(options.keyframe_window) + ", " + std::to_string(options.imu_window) +
                                ", " + std::to_string(options.max_iterations));
  }
  impl_ = std::make_unique<Impl>(options, cam0, cam1, T_i_c0, T_i_c1);
}

Estimator::~Estimator() = default;

void Estimator::add_imu(const common::ImuMeasurement& m) {
  if (!impl_->imu.empty() && m.t_ns <= impl_->imu.back().t_ns) return;  // out of order: the host guarantees order
  impl_->imu.push_back(m);
  if (impl_->initialized || impl_->warm) return;
  impl_->static_init.add(m);
  if (impl_->in_motion) impl_->in_motion->add_imu(m);
}

void Estimator::initialize_from(const common::NavState& state, const common::StartSigmas& sigmas) {
  impl_->warm = state;
  impl_->warm_sigmas = sigmas;
}

void Estimator::set_max_features(int n) {
  impl_->options.detector.max_features = n;
  impl_->detector.set_max_features(n);
}

void Estimator::set_max_iterations(int n) {
  if (n < 1) throw std::invalid_argument("okvis: max_iterations must be >= 1, got " + std::to_string(n));
  impl_->options.max_iterations = n;
}

bool Estimator::initialized() const { return impl_->initialized; }

common::NavState Estimator::newest_state() const {
  return impl_->pending ? impl_->pending->pose : impl_->window.newest().nav_state();
}

bool Estimator::has_pending() const { return impl_->pending.has_value(); }

void Estimator::set_split(bool on) { impl_->split = on; }

common::NavState Estimator::state_at(int64_t t_ns) const {
  return optimization::propagate_to(newest_state(), impl_->imu, t_ns, impl_->options.imu_noise, impl_->g_w);
}

Eigen::Isometry3d Estimator::T_i_c(int cam) const { return impl_->rig.T_i_c_iso[cam == 0 ? 0 : 1]; }

FrameReport Estimator::process_frame(int64_t stamp_ns, const cv::Mat& cam0, const cv::Mat& cam1) {
  FrameReport rep = track(stamp_ns, cam0, cam1);
  return rep.pending ? solve_pending() : rep;
}

FrameReport Estimator::track(int64_t stamp_ns, const cv::Mat& cam0, const cv::Mat& cam1) {
  Impl& s = *impl_;
  if (s.pending) solve_pending();
  const int64_t t_ns = stamp_ns + s.options.time_offset_ns;
  FrameReport rep;
  const int64_t c0 = core::thread_cpu_ns();
  // Starts triangulate from the stereo pairs, so cam1 is always detected
  // before the window runs.
  const bool with_cam1 = s.options.stereo_every_frame || !s.initialized;
  std::array<ImageFeatures, 2> images{s.detector.detect(cam0), with_cam1 ? s.detector.detect(cam1) : no_features()};
  rep.detected = static_cast<int>(images[0].keypoints.size() + images[1].keypoints.size());
  const int64_t c1 = core::thread_cpu_ns();
  rep.detection_ns = c1 - c0;

  if (!s.initialized && s.warm) {
    if (t_ns < s.warm->t_ns) return rep;
    s.trim_imu(s.warm->t_ns);
    const std::optional<common::NavState> state = s.warm_state_at(t_ns);
    if (!state) return rep;  // the IMU does not reach the frame yet
    const common::StartSigmas& sig = s.warm_sigmas;
    s.start(*state, std::move(images), sig.tilt, sig.velocity, rep, sig.gyro_bias, sig.accel_bias);
    s.warm.reset();
    rep.initialized_now = true;
    rep.matching_ns = core::thread_cpu_ns() - c1;
    rep.window_states = 1;
    return rep;
  }
  if (!s.initialized) {
    s.trim_imu(t_ns);
    const std::optional<common::StaticInitResult> init = s.static_init.try_initialize();
    if (init) {
      common::NavState state;
      state.t_ns = t_ns;
      state.q_w_i = init->q_w_i;
      state.b_g = init->bias_gyro;
      s.start(state, std::move(images), 0.02, init->forced ? 1.0 : 0.05, rep);
    } else {
      const std::optional<optimization::DynamicInitResult> moving =
          s.in_motion ? s.in_motion->add_frame(t_ns, cam0, cam1) : std::nullopt;
      if (!moving) return rep;
      const common::StartSigmas sigma = common::start_sigmas_from_covariance(moving->covariance);
      s.start(moving->state, std::move(images), sigma.tilt, sigma.velocity, rep, sigma.gyro_bias, sigma.accel_bias);
    }
    s.static_init.clear();
    s.in_motion.reset();
    rep.initialized_now = true;
    rep.matching_ns = core::thread_cpu_ns() - c1;
    rep.window_states = 1;
    return rep;
  }

  Frame& prev = s.window.newest();
  const common::NavState prev_state = prev.nav_state();
  std::shared_ptr<optimization::ImuPreintegration> imu;
  try {
    if (s.options.time_offset_ns > 0) {
      // The frame lies past the newest sample by up to t_d.
      imu = optimization::preintegrate_bridged(s.imu, prev.t_ns, t_ns, s.options.imu_noise, prev.bias());
    } else {
      imu = std::make_shared<optimization::ImuPreintegration>(
          optimization::preintegrate(s.imu, prev.t_ns, t_ns, s.options.imu_noise, prev.bias()));
    }
  } catch (const std::invalid_argument&) {
    imu.reset();  // no IMU over the interval: the frame is skipped
  }
  if (!imu) return rep;
  const common::ImuKinematics k = imu->predict({prev_state.q_w_i, prev_state.p_w_i, prev_state.v_w_i}, prev.bias(), s.g_w);
  common::NavState predicted = prev_state;
  predicted.t_ns = t_ns;
  predicted.q_w_i = k.q_w_i;
  predicted.p_w_i = k.p_w_i;
  predicted.v_w_i = k.v_w_i;

  auto frame = std::make_unique<Frame>();
  frame->set_nav_state(predicted);
  frame->imu_from_prev = imu;
  frame->images = std::move(images);
  Frame& f = *frame;
  for (int c = 0; c < (with_cam1 ? 2 : 1); ++c)
    match_by_projection(s.predictions(f, c), s.options.projection, f.images[static_cast<size_t>(c)]);
  const int64_t c2 = core::thread_cpu_ns();
  const std::optional<Eigen::Isometry3d> T_c0_w = s.reject_outliers(f);
  // The front-end's pose for a host that gives it before the solve, from
  // the RANSAC inliers alone (landmarks made from this frame would only
  // repeat the IMU prediction).
  std::optional<common::NavState> front_pose;
  if (T_c0_w && s.split) front_pose = s.front_end_pose(f, prev_state, predicted, *imu, *T_c0_w);
  if (T_c0_w && with_cam1) s.reject_cam1_outliers(f, *T_c0_w);
  const int64_t c3 = core::thread_cpu_ns();
  rep.ransac_ns = c3 - c2;
  rep.matched = static_cast<int>(std::count_if(f.images[0].landmark.begin(), f.images[0].landmark.end(),
                                               [](uint64_t id) { return id != 0; }));
  s.link_observations(f, 0);
  if (with_cam1) s.link_observations(f, 1);
  f.keyframe = s.needs_keyframe(f.images[0]);
  s.window.frames.push_back(std::move(frame));
  int64_t late_detection_ns = 0;
  if (f.keyframe && !with_cam1) {
    const int64_t d0 = core::thread_cpu_ns();
    f.images[1] = s.detector.detect(cam1);
    late_detection_ns = core::thread_cpu_ns() - d0;
    rep.detected += static_cast<int>(f.images[1].keypoints.size());
    s.match_cam1(f, T_c0_w);
  }
  // New landmarks in keyframes only: made in every frame (as OKVIS does)
  // they cost a third more solve time for no better accuracy here.
  if (f.keyframe) rep.stereo_matched = s.add_stereo_landmarks(f);
  rep.keyframe = f.keyframe;
  const int64_t c4 = core::thread_cpu_ns();
  rep.detection_ns += late_detection_ns;
  rep.matching_ns = (c2 - c1) + (c4 - c3) - late_detection_ns;

  TrackedFrame& w = s.pending.emplace();
  w.predicted = predicted;
  w.prev_state = prev_state;
  w.pose = predicted;
  w.with_cam1 = with_cam1;
  // The host's image is gone once add_frame returns; within process_frame a view is enough.
  if (!with_cam1 && !f.keyframe) w.cam1 = s.split ? cam1.clone() : cam1;
  if (front_pose) w.pose = *front_pose;
  rep.pending = true;
  w.rep = rep;
  return rep;
}

FrameReport Estimator::solve_pending() {
  Impl& s = *impl_;
  if (!s.pending) throw std::logic_error("okvis: solve_pending with no frame waiting");
  TrackedFrame w = std::move(*s.pending);
  s.pending.reset();
  FrameReport rep = w.rep;
  rep.pending = false;
  const common::NavState& predicted = w.predicted;
  const common::NavState& prev_state = w.prev_state;
  const bool with_cam1 = w.with_cam1;
  Frame& f = s.window.newest();
  const int64_t c4 = core::thread_cpu_ns();

  // Bias estimates far from a link's linearization point: integrate again.
  for (auto& fr : s.window.frames)
    if (fr->imu_from_prev) fr->imu_from_prev->repropagate_if_far(fr->bias(), 0.01, 0.1);
  backend::SolveSettings settings;
  settings.estimate_extrinsics = s.options.estimate_extrinsics && (s.options.extrinsics_every_frame || f.keyframe);
  settings.cauchy_scale = s.options.cauchy_scale;
  settings.max_iterations = s.options.max_iterations;
  settings.max_time_s = s.options.max_solver_time_s;
  settings.g_w = s.g_w;
  const backend::SolveResult solved = backend::solve_window(s.window, s.rig, settings);
  s.extrinsics_moved();
  backend::remove_outliers(s.window, s.rig, s.options.outlier_sigmas);
  rep.iterations = solved.iterations;
  rep.landmarks_used = solved.landmarks;
  const int64_t c5 = core::thread_cpu_ns();
  rep.solve_ns = c5 - c4;

  s.weak_frames = rep.matched < s.options.min_tracked ? s.weak_frames + 1 : 0;
  const std::string why = s.failure(f.nav_state(), predicted);
  if (!why.empty()) {
    // Restart from the IMU-propagated state (OKVIS initializes from the
    // propagated state in motion too), with the frame's features.
    rep.reset = true;
    rep.reset_reason = why;
    common::NavState restart = predicted;
    const bool finite = restart.p_w_i.allFinite() && restart.q_w_i.coeffs().allFinite() && restart.v_w_i.allFinite();
    if (!finite || restart.b_g.norm() > 1.0 || restart.b_a.norm() > 3.0) {
      restart = prev_state;
      restart.t_ns = f.t_ns;
      restart.b_g.setZero();
      restart.b_a.setZero();
    }
    std::array<ImageFeatures, 2> kept = std::move(s.window.newest().images);
    if (!with_cam1 && !f.keyframe) kept[1] = s.detector.detect(w.cam1);
    for (ImageFeatures& img : kept) std::fill(img.landmark.begin(), img.landmark.end(), 0);
    FrameReport restart_rep;
    s.start(restart, std::move(kept), 0.05, 0.5, restart_rep);
    rep.stereo_matched = restart_rep.stereo_matched;
    rep.window_states = 1;
    return rep;
  }

  s.slide();
  rep.marginalization_ns = core::thread_cpu_ns() - c5;
  rep.window_states = static_cast<int>(s.window.frames.size());
  // With t_d > 0 the frame's stamp lies before it: the IMU from there stays for state_at.
  s.trim_imu(s.window.newest().t_ns - std::max<int64_t>(s.options.time_offset_ns, 0));
  return rep;
}

}  // namespace crvios::okvis
