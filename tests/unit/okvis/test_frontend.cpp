// The okvis front-end and keyframe selection on frames rendered by the
// host's simulator (a short "medium" sequence, realistic images): stereo
// matches agree with the epipolar geometry, landmarks matched by projection
// land where the ground-truth pose puts them, and keyframes follow the
// camera's motion (none while the rig rests).
#include <crvios/common/plugin/calibration.hpp>
#include <crvios/host/dataset/euroc.hpp>
#include <crvios/host/eval/trajectory.hpp>
#include <crvios/okvis/estimator.hpp>
#include <crvios/okvis/keypoints.hpp>
#include <crvios/test_support/sequences.hpp>

#include <doctest/doctest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

namespace fs = std::filesystem;
using namespace crvios;

namespace {

struct Sequence {
  crvios_calibration abi{};
  common::plugin::Rig rig;
  std::vector<dataset::Event> events;  ///< IMU samples and frames (images loaded), in time order
  eval::Trajectory groundtruth;        ///< T_w_i
};

/// 3.5 s of the medium preset (2 s at rest), rendered once for all cases.
const Sequence& sequence() {
  static const Sequence s = [] {
    const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / "okvis_frontend" / "data";
    test_support::render_preset(dir, sim::Preset::Medium, 3.5, 7);
    dataset::EurocDataset d = dataset::EurocDataset::open(dir.string());
    const crvios_calibration abi = d.calibration().to_abi();
    Sequence out{abi, common::plugin::rig_from_abi(abi, common::plugin::Cameras::Stereo, "test"), {}, {}};
    dataset::Event e;
    while (d.next(e)) out.events.push_back(e);
    out.groundtruth = eval::read_trajectory(d.groundtruth_path().value());
    return out;
  }();
  return s;
}

const dataset::Frame& frame_at(const Sequence& s, double t_s) {
  const int64_t t0 = std::find_if(s.events.begin(), s.events.end(), [](const auto& e) {
                       return e.kind == dataset::Event::Kind::Frame;
                     })->frame.t_ns;
  for (const dataset::Event& e : s.events)
    if (e.kind == dataset::Event::Kind::Frame && e.frame.t_ns >= t0 + static_cast<int64_t>(t_s * 1e9)) return e.frame;
  throw std::runtime_error("no frame at " + std::to_string(t_s));
}

/// The estimator's options with the sequence's IMU calibration.
okvis::EstimatorOptions estimator_options(const Sequence& s) {
  okvis::EstimatorOptions o;
  o.imu_noise = optimization::ImuNoise::from_abi(s.abi.imu);
  o.gravity = s.abi.imu.gravity_magnitude;
  o.init.gravity = o.gravity;
  return o;
}

Eigen::Isometry3d T_w_i_at(const Sequence& s, int64_t t_ns) {
  const auto it = std::min_element(s.groundtruth.begin(), s.groundtruth.end(), [&](const auto& a, const auto& b) {
    return std::llabs(a.t_ns - t_ns) < std::llabs(b.t_ns - t_ns);
  });
  REQUIRE(std::llabs(it->t_ns - t_ns) < 3'000'000);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = it->q.normalized().toRotationMatrix();
  T.translation() = it->p;
  return T;
}

}  // namespace

TEST_CASE("okvis front-end: Harris keypoints spread over the image, BRISK descriptors, Hamming") {
  const Sequence& s = sequence();
  const dataset::Frame& f = frame_at(s, 2.8);
  okvis::DetectorOptions o;
  o.max_features = 200;
  const okvis::Detector detector(o);
  const okvis::ImageFeatures features = detector.detect(f.images[0]);
  REQUIRE(features.keypoints.size() > 150);
  CHECK(features.keypoints.size() <= 200);
  CHECK(features.descriptors.rows == static_cast<int>(features.keypoints.size()));
  CHECK(features.descriptors.cols == okvis::kDescriptorBytes);
  // Uniformity: every cell of the 4 x 5 grid holds keypoints, none more
  // than a third of them, and no two closer than min_distance.
  std::map<int, int> per_cell;
  for (const okvis::Keypoint& k : features.keypoints)
    ++per_cell[static_cast<int>(k.uv.y() * 4 / f.images[0].rows) * 5 + static_cast<int>(k.uv.x() * 5 / f.images[0].cols)];
  CHECK(per_cell.size() == 20);
  for (const auto& [cell, n] : per_cell) CHECK(n < static_cast<int>(features.keypoints.size()) / 3);
  double closest = 1e9;
  for (size_t a = 0; a < features.keypoints.size(); ++a)
    for (size_t b = a + 1; b < features.keypoints.size(); ++b)
      closest = std::min(closest, (features.keypoints[a].uv - features.keypoints[b].uv).cwiseAbs().maxCoeff());
  // min_distance holds between the integer maxima; the sub-pixel
  // refinement moves each by at most a pixel.
  CHECK(closest > o.min_distance - 2);
  const uint8_t* d0 = features.descriptors.ptr<uint8_t>(0);
  const uint8_t* d1 = features.descriptors.ptr<uint8_t>(1);
  CHECK(okvis::hamming(d0, d0) == 0);
  CHECK(okvis::hamming(d0, d1) == okvis::hamming(d1, d0));
  CHECK(okvis::hamming(d0, d1) > 0);
}

namespace {

/// A bright right-angled wedge on a dark ground, its apex at (x0, y0) and
/// turned by angle_rad; each pixel is the mean of 8 x 8 samples (the pixel
/// area), then blurred by a Gaussian of 1 px (the optics).
cv::Mat corner_image(double x0, double y0, double angle_rad) {
  cv::Mat area(160, 200, CV_32F);
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (int y = 0; y < area.rows; ++y) {
    for (int x = 0; x < area.cols; ++x) {
      int bright = 0;
      for (int j = 0; j < 8; ++j) {
        for (int i = 0; i < 8; ++i) {
          const double u = x + (i + 0.5) / 8.0 - 0.5 - x0, v = y + (j + 0.5) / 8.0 - 0.5 - y0;
          bright += (c * u + s * v > 0.0 && -s * u + c * v > 0.0) ? 1 : 0;
        }
      }
      area.at<float>(y, x) = static_cast<float>(50.0 + 150.0 * bright / 64.0);
    }
  }
  cv::Mat blurred, image;
  cv::GaussianBlur(area, blurred, cv::Size(0, 0), 1.0);
  blurred.convertTo(image, CV_8U);  // rounds
  return image;
}

}  // namespace

TEST_CASE("okvis front-end: keypoints follow a sub-pixel shift of the image") {
  // The same corner moved by fractions of a pixel: a detector that
  // localizes it well reports the same offset from the apex each time. The
  // Harris peak of a corner lies a little inside the apex, so the offset
  // itself is not zero; its spread over the shifts is the localization
  // error a track sees. Integer maxima spread by about 0.4 px (RMS).
  okvis::DetectorOptions o;
  o.max_features = 10;
  okvis::DetectorOptions integer = o;
  integer.subpixel = false;
  const okvis::Detector refined(o), rounded(integer);
  for (const double angle : {0.3, 0.8, 1.3}) {
    CAPTURE(angle);
    std::vector<Eigen::Vector2d> refined_offsets, rounded_offsets;
    for (int k = 0; k < 16; ++k) {
      const Eigen::Vector2d apex(97.1 + 0.25 * (k % 4), 81.05 + 0.25 * (k / 4));
      const cv::Mat image = corner_image(apex.x(), apex.y(), angle);
      for (const okvis::Detector* detector : {&refined, &rounded}) {
        const okvis::ImageFeatures f = detector->detect(image);
        REQUIRE(!f.keypoints.empty());
        const auto nearest = std::min_element(f.keypoints.begin(), f.keypoints.end(), [&](const auto& a, const auto& b) {
          return (a.uv - apex).norm() < (b.uv - apex).norm();
        });
        REQUIRE((nearest->uv - apex).norm() < 3.0);
        (detector == &refined ? refined_offsets : rounded_offsets).push_back(nearest->uv - apex);
      }
    }
    auto rms_spread = [](const std::vector<Eigen::Vector2d>& d) {
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const Eigen::Vector2d& x : d) mean += x / static_cast<double>(d.size());
      double sum = 0.0;
      for (const Eigen::Vector2d& x : d) sum += (x - mean).squaredNorm();
      return std::sqrt(sum / static_cast<double>(d.size()));
    };
    const double refined_rms = rms_spread(refined_offsets), rounded_rms = rms_spread(rounded_offsets);
    MESSAGE("angle " << angle << ": keypoint offset spread over 16 shifts, refined " << refined_rms
                     << " px RMS, integer " << rounded_rms << " px RMS");
    CHECK(rounded_rms > 0.3);
    CHECK(refined_rms < 0.12);
  }
}

TEST_CASE("okvis front-end: stereo matches triangulate, projection matching finds the landmarks where the true pose puts them") {
  const Sequence& s = sequence();
  const okvis::Detector detector(okvis::DetectorOptions{});
  const dataset::Frame& a = frame_at(s, 2.8);
  const dataset::Frame& b = frame_at(s, 3.0);  // four frames later, in motion
  okvis::ImageFeatures a0 = detector.detect(a.images[0]), a1 = detector.detect(a.images[1]);
  const Eigen::Isometry3d T_c1_c0 = s.rig.T_c1_c0();
  const std::vector<okvis::StereoMatch> pairs =
      okvis::match_stereo(a0, a1, s.rig.cam0, *s.rig.cam1, T_c1_c0, okvis::StereoMatchOptions{});
  MESSAGE(pairs.size() << " stereo matches of " << a0.keypoints.size() << " keypoints");
  REQUIRE(pairs.size() > 60);
  for (const okvis::StereoMatch& m : pairs) {
    CHECK(m.p_c0.z() > 0.2);
    const Eigen::Vector2d uv1 = s.rig.cam1->project(T_c1_c0 * m.p_c0);
    CHECK((uv1 - a1.keypoints[static_cast<size_t>(m.i1)].uv).norm() < 3.0);
  }

  // The stereo points, placed in w with the true pose of frame a, projected
  // into frame b with its true pose and matched by descriptor.
  const Eigen::Isometry3d T_w_c0a = T_w_i_at(s, a.t_ns) * s.rig.T_i_c0;
  const Eigen::Isometry3d T_c0b_w = (T_w_i_at(s, b.t_ns) * s.rig.T_i_c0).inverse();
  okvis::ImageFeatures b0 = detector.detect(b.images[0]);
  std::vector<okvis::ProjectedLandmark> predicted;
  std::map<uint64_t, Eigen::Vector2d> truth;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const Eigen::Vector3d p_c = T_c0b_w * (T_w_c0a * pairs[k].p_c0);
    if (p_c.z() < 0.2) continue;
    const Eigen::Vector2d uv = s.rig.cam0.project(p_c);
    if (!s.rig.cam0.in_image(uv, 20.0)) continue;
    predicted.push_back({k + 1, uv, {a0.descriptors.ptr<uint8_t>(pairs[k].i0)}});
    truth[k + 1] = uv;
  }
  REQUIRE(predicted.size() > 40);
  const int matched = okvis::match_by_projection(predicted, okvis::ProjectionMatchOptions{}, b0);
  std::vector<double> errors;
  for (size_t k = 0; k < b0.keypoints.size(); ++k)
    if (b0.landmark[k] != 0) errors.push_back((b0.keypoints[k].uv - truth.at(b0.landmark[k])).norm());
  REQUIRE(static_cast<int>(errors.size()) == matched);
  std::sort(errors.begin(), errors.end());
  const double within_3px =
      static_cast<double>(std::count_if(errors.begin(), errors.end(), [](double e) { return e < 3.0; })) /
      static_cast<double>(errors.size());
  MESSAGE(matched << " of " << predicted.size() << " landmarks matched, median error " << errors[errors.size() / 2]
                  << " px, " << 100.0 * within_3px << " % within 3 px");
  // A floor on recall; precision is what the two checks after it hold. The
  // rendered frames differ in the last bits between compilers, and so does the
  // share matched: 35 of 83 with GCC (29 of 79 at integer keypoints; 24 of 77
  // with clang, ASan build, at integer keypoints). Most landmarks missed here
  // have their keypoint re-detected within 1.5 px, at a Hamming distance just
  // above max_hamming.
  CHECK(matched > static_cast<int>(predicted.size()) / 4);
  // The search radius is 20 px: wrong matches would spread over it.
  CHECK(errors[errors.size() / 2] < 1.5);
  CHECK(within_3px > 0.9);
}

TEST_CASE("okvis keyframes: one at the start, none more at rest, then a steady share in motion") {
  const Sequence& s = sequence();
  okvis::Estimator estimator(estimator_options(s), s.rig.cam0, *s.rig.cam1, s.rig.T_i_c0, s.rig.T_i_c1);
  int64_t t_first = -1;
  int keyframes_rest = 0, keyframes_motion = 0, frames_motion = 0, resets = 0;
  for (const dataset::Event& e : s.events) {
    if (e.kind == dataset::Event::Kind::Imu) {
      estimator.add_imu({e.imu.t_ns, e.imu.gyro_i, e.imu.accel_i});
      continue;
    }
    if (t_first < 0) t_first = e.frame.t_ns;
    const okvis::FrameReport r = estimator.process_frame(e.frame.t_ns, e.frame.images[0], e.frame.images[1]);
    resets += r.reset ? 1 : 0;
    const double t = 1e-9 * static_cast<double>(e.frame.t_ns - t_first);
    if (t < 1.8) {
      keyframes_rest += r.keyframe ? 1 : 0;
    } else if (t > 2.5) {
      ++frames_motion;
      keyframes_motion += r.keyframe ? 1 : 0;
    }
  }
  MESSAGE("keyframes: " << keyframes_rest << " at rest, " << keyframes_motion << " of " << frames_motion
                        << " frames in motion");
  REQUIRE(estimator.initialized());
  CHECK(resets == 0);
  CHECK(keyframes_rest == 1);  // the first frame
  CHECK(keyframes_motion >= 2);
  CHECK(keyframes_motion < frames_motion * 3 / 4);
  const Eigen::Isometry3d T_true = T_w_i_at(s, estimator.newest_state().t_ns);
  const Eigen::Isometry3d T_first = T_w_i_at(s, t_first);
  // Displacement since the start, compared in the estimator's yaw-free frame
  // only by length (yaw is unobservable and the world frames differ by it).
  const double travelled_true = (T_true.translation() - T_first.translation()).norm();
  const double travelled_est = estimator.newest_state().p_w_i.norm();
  MESSAGE("displacement since the start: " << travelled_est << " m estimated, " << travelled_true << " m true");
  CHECK(std::abs(travelled_est - travelled_true) < 0.1 + 0.1 * travelled_true);
}

TEST_CASE("okvis online extrinsics: a rotated camera-IMU calibration is pulled back towards the truth") {
  // Both cameras handed to the estimator turned by 1 deg about an axis
  // through the rig (the same error for the pair, as a wrong cam0-IMU
  // calibration of a stereo rig gives): in motion, the reprojections of the
  // window disagree with the IMU unless the extrinsics move back.
  const Sequence& s = sequence();
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Matrix3d R_err = Eigen::AngleAxisd(1.0 * M_PI / 180.0, axis).toRotationMatrix();
  Eigen::Isometry3d T_i_c0 = s.rig.T_i_c0, T_i_c1 = s.rig.T_i_c1;
  T_i_c0.linear() = R_err * T_i_c0.linear();
  T_i_c1.linear() = R_err * T_i_c1.linear();
  auto rotation_error_deg = [&](const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
    return Eigen::AngleAxisd(estimate.linear().transpose() * truth.linear()).angle() * 180.0 / M_PI;
  };
  for (const bool estimate : {true, false}) {
    CAPTURE(estimate);
    okvis::EstimatorOptions o = estimator_options(s);
    o.estimate_extrinsics = estimate;
    okvis::Estimator estimator(o, s.rig.cam0, *s.rig.cam1, T_i_c0, T_i_c1);
    int resets = 0;
    for (const dataset::Event& e : s.events) {
      if (e.kind == dataset::Event::Kind::Imu) {
        estimator.add_imu({e.imu.t_ns, e.imu.gyro_i, e.imu.accel_i});
        continue;
      }
      resets += estimator.process_frame(e.frame.t_ns, e.frame.images[0], e.frame.images[1]).reset ? 1 : 0;
    }
    REQUIRE(estimator.initialized());
    CHECK(resets == 0);
    // The written calibration is itself off the rendered rig by a Kalibr-size
    // error (0.1 deg per axis, 1 sigma); it is the reference here.
    const double e0 = rotation_error_deg(estimator.T_i_c(0), s.rig.T_i_c0);
    const double e1 = rotation_error_deg(estimator.T_i_c(1), s.rig.T_i_c1);
    MESSAGE(std::string(estimate ? "estimated" : "held") << " extrinsics after 3.5 s: rotation error cam0 " << e0 << " deg, cam1 "
                                              << e1 << " deg (given: 1 deg)");
    if (estimate) {
      CHECK(e0 < 0.5);
      CHECK(e1 < 0.5);
    } else {
      CHECK(e0 == doctest::Approx(1.0).epsilon(1e-6));
    }
  }
}

TEST_CASE("okvis started in motion: the dynamic initializer gives the first pose within 1.5 s") {
  // The rendered sequence from 2.3 s on, with no IMU before: a start in
  // flight (the rig left its rest at 2 s). The static initializer never
  // sees a still window; the window starts from the shared dynamic one.
  const Sequence& s = sequence();
  okvis::Estimator estimator(estimator_options(s), s.rig.cam0, *s.rig.cam1, s.rig.T_i_c0, s.rig.T_i_c1);
  int64_t t_first = -1;
  for (const dataset::Event& e : s.events)
    if (e.kind == dataset::Event::Kind::Frame) {
      t_first = e.frame.t_ns;
      break;
    }
  const int64_t t_start = t_first + 2'300'000'000LL;
  double first_pose_s = -1.0;
  int resets = 0;
  for (const dataset::Event& e : s.events) {
    const int64_t t = e.kind == dataset::Event::Kind::Imu ? e.imu.t_ns : e.frame.t_ns;
    if (t < t_start) continue;
    if (e.kind == dataset::Event::Kind::Imu) {
      estimator.add_imu({e.imu.t_ns, e.imu.gyro_i, e.imu.accel_i});
      continue;
    }
    const okvis::FrameReport r = estimator.process_frame(e.frame.t_ns, e.frame.images[0], e.frame.images[1]);
    resets += r.reset ? 1 : 0;
    if (r.initialized_now) first_pose_s = 1e-9 * static_cast<double>(e.frame.t_ns - t_start);
  }
  MESSAGE("okvis in motion: first pose " << first_pose_s << " s after the start");
  REQUIRE(estimator.initialized());
  CHECK(first_pose_s <= 1.5);
  CHECK(resets == 0);
  // The newest velocity against the truth's, both in the body frame.
  const common::NavState now = estimator.newest_state();
  const double dt = 0.02;
  const Eigen::Isometry3d T0 = T_w_i_at(s, now.t_ns - static_cast<int64_t>(dt * 1e9));
  const Eigen::Isometry3d T1 = T_w_i_at(s, now.t_ns);
  const Eigen::Vector3d v_true_b = T1.linear().transpose() * (T1.translation() - T0.translation()) / dt;
  const Eigen::Vector3d v_est_b = now.q_w_i.toRotationMatrix().transpose() * now.v_w_i;
  MESSAGE("velocity at the end: " << v_est_b.transpose() << " estimated, " << v_true_b.transpose() << " true (body)");
  CHECK((v_est_b - v_true_b).norm() < 0.1 + 0.1 * v_true_b.norm());
}
