// The realistic camera's pieces (auto-exposure steps, velocity blur,
// vignetting, lighting), the calibration error of the written files, and
// that a realistic sequence is as deterministic as a clean one.
#include <doctest/doctest.h>

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/sim/camera_effects.hpp"
#include "crvios/host/sim/calibration_error.hpp"
#include "crvios/host/sim/renderer.hpp"
#include "crvios/host/sim/simulator.hpp"
#include "sim_test_util.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <set>

using namespace crvios::sim;

TEST_CASE("auto-exposure moves in whole steps of the ratio, within the bound, the same for a seed") {
  const ExposureSteps a(0, 60, 1.15, 0.5, 3, 7), b(0, 60, 1.15, 0.5, 3, 7), c(0, 60, 1.15, 0.5, 3, 8);
  std::set<long> levels;
  int changes = 0, differs = 0;
  double last = a.factor(0);
  for (double t = 0; t < 60; t += 0.05) {
    const double f = a.factor(t);
    CHECK(f == b.factor(t));
    differs += f != c.factor(t);
    const double k = std::log(f) / std::log(1.15);
    CHECK(std::abs(k - std::round(k)) < 1e-9);
    CHECK(std::abs(k) <= 3 + 1e-9);
    levels.insert(std::lround(k));
    changes += f != last;
    last = f;
  }
  // ~30 events in 60 s at 0.5 Hz.
  CHECK(changes >= 15);
  CHECK(changes <= 50);
  CHECK(levels.size() >= 3);
  CHECK(differs > 0);
  const ExposureSteps off(0, 60, 1.15, 0.0, 3, 7);
  CHECK(off.factor(30) == 1.0);
}

TEST_CASE("velocity blur: none at rest; a yaw rate smears a vertical edge by f * omega * T") {
  crvios::CameraCalibration cam;
  cam.width = 200;
  cam.height = 100;
  cam.fx = cam.fy = 200;
  cam.cx = 100;
  cam.cy = 50;
  const CameraRays rays(cam);
  cv::Mat sharp(100, 200, CV_32F, cv::Scalar(0.2f));
  sharp(cv::Rect(100, 0, 100, 100)).setTo(0.8f);
  // A fronto-parallel wall 2 m away: depth along the ray = 2 / cos.
  cv::Mat depth(100, 200, CV_32F);
  for (int r = 0; r < 100; ++r)
    for (int c = 0; c < 200; ++c) depth.at<float>(r, c) = 2.0f / rays.ray[static_cast<size_t>(r * 200 + c)].z();
  cv::Mat out;
  velocity_blur(sharp, depth, rays, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 200, 200, 0.01, 16, out);
  CHECK(cv::norm(out, sharp, cv::NORM_INF) < 1e-6);
  // omega about the camera y axis 1 rad/s, T = 40 ms: 8 px of motion at the centre.
  velocity_blur(sharp, depth, rays, Eigen::Vector3d(0, 1, 0), Eigen::Vector3d::Zero(), 200, 200, 0.04, 16, out);
  int ramp = 0;
  for (int c = 80; c < 120; ++c) {
    const float v = out.at<float>(50, c);
    ramp += v > 0.25f && v < 0.75f;
  }
  CHECK(ramp >= 6);
  CHECK(ramp <= 9);
  // Far from the edge nothing changes.
  CHECK(out.at<float>(50, 20) == doctest::Approx(0.2f));
}

TEST_CASE("vignetting is 1 at the principal point and 1 - strength at the farthest corner") {
  const auto g = vignetting_gain(100, 60, 40, 30, 0.3);
  CHECK(g[30 * 100 + 40] == doctest::Approx(1.0));
  CHECK(g[59 * 100 + 99] == doctest::Approx(1.0 - 0.3 * (59.0 * 59 + 29 * 29) / (60.0 * 60 + 30 * 30)).epsilon(1e-5));
  CHECK(g[0] > g[59 * 100 + 99]);
}

TEST_CASE("ceiling lights: 1 at the centre of the floor, less in a corner and on a wall") {
  const Eigen::AlignedBox3d room(Eigen::Vector3d(-4, -4, 0), Eigen::Vector3d(4, 4, 4));
  const Lighting l = Lighting::ceiling_grid(room, 0.4f);
  CHECK(l.lights.size() == 9);
  const Eigen::Vector3f eye(0, 0, 1.5f);
  const float under = l.irradiance(Eigen::Vector3f(0, 0, 0), 2, eye);
  const float corner = l.irradiance(Eigen::Vector3f(-3.9f, -3.9f, 0), 2, eye);
  const float wall = l.irradiance(Eigen::Vector3f(-4, 0, 1.5f), 0, eye);
  CHECK(under > corner);
  CHECK(under > wall);
  CHECK(corner >= 0.4f);
  CHECK(under == doctest::Approx(1.0));  // normalized to 1 at the centre of the floor
}

TEST_CASE("calibration error: none leaves the rig unchanged; the default is of Kalibr size and seeded") {
  const crvios::Calibration truth = crvios::Calibration::euroc();
  const crvios::Calibration same = perturb_calibration(truth, CalibrationErrorOptions::none(), 3);
  CHECK(same.cameras[0].fx == truth.cameras[0].fx);
  CHECK((same.cameras[1].T_b_c.matrix() - truth.cameras[1].T_b_c.matrix()).norm() < 1e-15);
  const CalibrationErrorOptions o;
  const crvios::Calibration a = perturb_calibration(truth, o, 3), b = perturb_calibration(truth, o, 3);
  CHECK(a.cameras[0].fx == b.cameras[0].fx);
  CHECK(a.cameras[0].fx != truth.cameras[0].fx);
  CHECK(std::abs(a.cameras[0].fx - truth.cameras[0].fx) < 5 * o.focal_px);
  const nlohmann::json j = calibration_error_json(truth, a);
  const double rot = j["cameras"][0]["T_b_c_error"]["rotation_deg"], trans = j["cameras"][0]["T_b_c_error"]["translation_mm"];
  CHECK(rot > 0);
  CHECK(rot < 5 * std::sqrt(3.0) * o.rotation_deg);
  CHECK(trans < 5 * std::sqrt(3.0) * o.translation_mm);
  const double base = j["cameras"][1]["T_c0_c_error"]["translation_mm"];
  CHECK(base > 0);
  CHECK(base < 5 * std::sqrt(3.0) * o.baseline_mm);
}

TEST_CASE("distortion error: pixel displacement of the requested size, k1 and k2 anti-correlated as a calibration leaves them") {
  const crvios::Calibration truth = crvios::Calibration::euroc();
  const crvios::CameraCalibration& cam0 = truth.cameras[0];
  const double target = 0.1;
  std::vector<double> rms;
  double k1k2 = 0, k1k1 = 0, k2k2 = 0;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    const std::vector<double> d = crvios::sim::distortion_error(cam0, target, seed);
    REQUIRE(d.size() == cam0.distortion_coefficients.size());
    std::vector<double> c = cam0.distortion_coefficients;
    for (size_t k = 0; k < c.size(); ++k) c[k] += d[k];
    const crvios::sim::DisplacementStats s = crvios::sim::distortion_displacement(cam0, c);
    CHECK(s.max_px >= s.rms_px);
    rms.push_back(s.rms_px);
    k1k2 += d[0] * d[1];
    k1k1 += d[0] * d[0];
    k2k2 += d[1] * d[1];
  }
  double mean_square = 0;
  for (double r : rms) mean_square += r * r;
  mean_square /= static_cast<double>(rms.size());
  // E[rms^2] = target^2 by construction; 200 draws of a 4-dof quadratic form.
  CHECK(std::sqrt(mean_square) == doctest::Approx(target).epsilon(0.15));
  CHECK(k1k2 / std::sqrt(k1k1 * k2k2) < -0.8);
  // The old independent draws (0.002 on k1 and k2): a displacement of pixels, not tenths.
  std::vector<double> independent = cam0.distortion_coefficients;
  independent[0] += 0.002;
  independent[1] += 0.002;
  CHECK(crvios::sim::distortion_displacement(cam0, independent).rms_px > 5 * target);
  CHECK(crvios::sim::distortion_error(cam0, 0.0, 1) == std::vector<double>(4, 0.0));
}

TEST_CASE("calibration error: a principal point error is absorbed into the written camera rotation, as a calibration does") {
  const crvios::Calibration truth = crvios::Calibration::euroc();
  CalibrationErrorOptions o = CalibrationErrorOptions::none();
  o.principal_px = 2.0;  // large, so that the unabsorbed case cannot pass by chance
  o.focal_px = 0.3;
  // The body-frame direction of each camera's image centre, and where the
  // written calibration puts it.
  auto centre_error_px = [&](const crvios::Calibration& written, size_t k) {
    const crvios::CameraCalibration& t = truth.cameras[k];
    const crvios::core::CameraModel mt = crvios::sim::camera_model(t), mw = crvios::sim::camera_model(written.cameras[k]);
    const Eigen::Vector3d d_b = t.T_b_c.linear() * mt.unproject(Eigen::Vector2d(t.cx, t.cy));
    const Eigen::Vector3d d_c = written.cameras[k].T_b_c.linear().transpose() * d_b;
    return (mw.project(d_c) - Eigen::Vector2d(t.cx, t.cy)).norm();
  };
  const crvios::Calibration absorbed = perturb_calibration(truth, o, 5);
  o.absorb_ray_rotation = false;
  const crvios::Calibration independent = perturb_calibration(truth, o, 5);
  for (size_t k = 0; k < 2; ++k) {
    CHECK(absorbed.cameras[k].cx == independent.cameras[k].cx);
    CHECK(std::abs(absorbed.cameras[k].cx - truth.cameras[k].cx) > 0.0);
    CHECK(centre_error_px(absorbed, k) < 0.05);
  }
  CHECK(centre_error_px(independent, 0) + centre_error_px(independent, 1) > 0.5);
}

TEST_CASE("a realistic sequence is byte-identical for a seed; its sensor.yaml differs from the truth in sim.json") {
  auto render = [](const std::string& dir, int threads) {
    SimOptions o;
    o.out_dir = dir;
    o.preset = Preset::Medium;
    o.duration_s = 0.25;
    o.stationary_s = 0.1;
    o.seed = 4;
    o.threads = threads;
    o.objects = 4;
    o.effects = ImageEffects::realistic();
    o.sparse_texture = RoomTextureOptions{};
    o.calibration_error = CalibrationErrorOptions{};
    o.imu_vibration = true;
    const SimSetup setup = prepare_simulation(o);
    write_simulation(setup, o);
    return setup.written_calibration;
  };
  const std::string a = test::tmp_dir("real_a"), b = test::tmp_dir("real_b");
  const crvios::Calibration written = render(a, 2);
  render(b, 1);
  for (const char* f : {"mav0/cam0/sensor.yaml", "mav0/imu0/data.csv", "sim.json"})
    CHECK_MESSAGE(test::read_bytes(std::string(a) + "/" + f) == test::read_bytes(std::string(b) + "/" + f), f);
  auto ds = crvios::dataset::EurocDataset::open(a);
  CHECK(ds.calibration().cameras[0].fx == doctest::Approx(written.cameras[0].fx));
  CHECK(ds.calibration().cameras[0].fx != crvios::Calibration::euroc().cameras[0].fx);
  crvios::dataset::Event e;
  crvios::dataset::Event e2;
  auto db = crvios::dataset::EurocDataset::open(b);
  size_t frames = 0;
  while (ds.next(e)) {
    REQUIRE(db.next(e2));
    if (e.kind != crvios::dataset::Event::Kind::Frame) continue;
    ++frames;
    CHECK(cv::norm(e.frame.images[0], e2.frame.images[0], cv::NORM_INF) == 0);
  }
  CHECK(frames == 6);
  std::ifstream in(std::string(a) + "/sim.json");
  const nlohmann::json info = nlohmann::json::parse(in);
  CHECK(info["calibration_truth"]["cameras"][0]["true"]["fx"] == crvios::Calibration::euroc().cameras[0].fx);
  CHECK(info["effects"]["texture"] == "sparse");
  CHECK(info["imu_noise"]["vibration"] == true);
}

TEST_CASE("the rotor vibration is gated off while the rig stands at the start, and on 1 s before it moves") {
  SimOptions o;
  o.out_dir = test::tmp_dir("vibration_gate");
  o.preset = Preset::Medium;
  o.duration_s = 5.0;
  o.stationary_s = 3.0;
  o.seed = 2;
  o.write_images = false;
  o.imu_vibration = true;
  const SimSetup setup = prepare_simulation(o);
  write_simulation(setup, o);
  // The preset's speed passes 0.05 m/s a little after its 3 s of rest.
  CHECK(setup.imu_noise.vibration_onset_s > 1.9);
  CHECK(setup.imu_noise.vibration_onset_s < 2.6);
  std::ifstream csv(o.out_dir + "/mav0/imu0/data.csv");
  REQUIRE(csv.good());
  std::vector<double> before, after;  // accelerometer x at rest
  std::string line;
  int64_t t0 = -1;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream fields(line);
    std::string cell;
    while (std::getline(fields, cell, ',')) v.push_back(std::stod(cell));
    REQUIRE(v.size() == 7);
    const auto t_ns = static_cast<int64_t>(v[0]);
    if (t0 < 0) t0 = t_ns;
    const double t = static_cast<double>(t_ns - t0) * 1e-9;
    if (t < 1.5) before.push_back(v[4]);
    if (t > setup.imu_noise.vibration_onset_s + 0.6 && t < 3.0) after.push_back(v[4]);
  }
  auto stddev = [](const std::vector<double>& v) {
    double m = 0, s2 = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) s2 += (x - m) * (x - m);
    return std::sqrt(s2 / static_cast<double>(v.size()));
  };
  REQUIRE(before.size() > 200);
  REQUIRE(after.size() > 20);
  MESSAGE("accelerometer x std at rest: " << stddev(before) << " m/s^2 before the onset, " << stddev(after) << " after");
  CHECK(stddev(before) < 0.1);
  CHECK(stddev(after) > 3.0 * stddev(before));
}
