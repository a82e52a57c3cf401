// `crvios sim --trajectory <real EuRoC ground truth>`: the written ground
// truth matches the input within the interpolation error, carries the
// file's biases, and the IMU of the replayed motion integrates back to it.
#include <doctest/doctest.h>

#include "crvios/host/eval/trajectory.hpp"
#include "crvios/host/sim/ground_truth_input.hpp"
#include "crvios/host/sim/simulator.hpp"
#include "sim_test_util.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace crvios::sim;
namespace fs = std::filesystem;

namespace {

const std::string kV102 = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc/groundtruth/V1_02_medium.csv";

/// Rows of an ASL ground-truth csv: t, p(3), q wxyz(4), v(3), bg(3), ba(3).
std::vector<std::vector<double>> read_rows(const std::string& path, std::vector<int64_t>& t_ns) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string f;
    std::vector<double> r;
    std::getline(ss, f, ',');
    t_ns.push_back(std::stoll(f));
    while (std::getline(ss, f, ',')) r.push_back(std::stod(f));
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("sim --trajectory V1_02_medium: written ground truth matches the input within interpolation error") {
  if (!fs::exists(kV102)) {
    MESSAGE("SKIPPED: shared EuRoC ground truth not found at " << kV102);
    return;
  }
  SimOptions o;
  o.out_dir = test::tmp_dir("v102");
  o.trajectory_path = kV102;
  o.duration_s = 12.0;
  o.write_images = false;
  const SimSetup setup = prepare_simulation(o);
  write_simulation(setup, o);
  REQUIRE(setup.fit.has_value());
  MESSAGE("V1_02 spline fit residual over the whole file: position RMS " << setup.fit->position_rmse_m * 1e3
                                                                        << " mm (max " << setup.fit->position_max_m * 1e3
                                                                        << "), rotation RMS " << setup.fit->rotation_rmse_deg
                                                                        << " deg (max " << setup.fit->rotation_max_deg << ")");
  CHECK(setup.fit->position_rmse_m < 0.5e-3);
  CHECK(setup.fit->rotation_rmse_deg < 0.05);

  std::vector<int64_t> t_in, t_out;
  const auto in = read_rows(kV102, t_in);
  const auto out = read_rows(o.out_dir + "/mav0/state_groundtruth_estimate0/data.csv", t_out);
  REQUIRE(out.size() == 2401);  // 12 s at 200 Hz
  CHECK(t_out.front() == t_in.front());
  // Compare at the input's own samples (nearest output sample within 1 us;
  // both are 200 Hz, the input's stamps jitter by < 1 us).
  double sp = 0, sr = 0, sv = 0, worst_p = 0;
  size_t n = 0, j = 0;
  for (size_t i = 0; i < t_in.size() && t_in[i] <= t_out.back(); ++i) {
    while (j + 1 < t_out.size() && std::llabs(t_out[j + 1] - t_in[i]) < std::llabs(t_out[j] - t_in[i])) ++j;
    if (std::llabs(t_out[j] - t_in[i]) > 1000) continue;
    const Eigen::Vector3d p_in(in[i][0], in[i][1], in[i][2]), p_out(out[j][0], out[j][1], out[j][2]);
    const Eigen::Quaterniond q_in(in[i][3], in[i][4], in[i][5], in[i][6]), q_out(out[j][3], out[j][4], out[j][5], out[j][6]);
    const Eigen::Vector3d v_in(in[i][7], in[i][8], in[i][9]), v_out(out[j][7], out[j][8], out[j][9]);
    const double ep = (p_in - p_out).norm();
    sp += ep * ep;
    worst_p = std::max(worst_p, ep);
    const double er = q_in.normalized().angularDistance(q_out) * 180 / M_PI;
    sr += er * er;
    sv += (v_in - v_out).squaredNorm();
    ++n;
  }
  REQUIRE(n > 2000);
  const double rp = std::sqrt(sp / n), rr = std::sqrt(sr / n), rv = std::sqrt(sv / n);
  MESSAGE("first 12 s of V1_02, sim ground truth vs input: position RMS " << rp * 1e3 << " mm (max " << worst_p * 1e3
                                                                          << "), rotation RMS " << rr
                                                                          << " deg, velocity RMS " << rv << " m/s");
  CHECK(rp < 0.5e-3);
  CHECK(worst_p < 2e-3);
  CHECK(rr < 0.05);
  CHECK(rv < 0.03);
  // Initial biases are the file's first-row biases.
  for (int k = 0; k < 6; ++k) CHECK(out.front()[10 + k] == doctest::Approx(in.front()[10 + k]).epsilon(1e-9));
}

TEST_CASE("noise-free IMU of the replayed V1_02 motion integrates back to its ground truth") {
  if (!fs::exists(kV102)) {
    MESSAGE("SKIPPED: shared EuRoC ground truth not found at " << kV102);
    return;
  }
  const GroundTruthInput input = read_ground_truth_input(kV102);
  const crvios::core::Trajectory traj = fit_ground_truth(input);
  const crvios::Calibration calib = crvios::Calibration::euroc();
  std::vector<int64_t> t;
  const double start = 20.0;  // in the middle of the flight
  for (int64_t k = 0; k <= 2000; ++k) t.push_back(static_cast<int64_t>(start * 1e9) + k * 5'000'000);
  ImuNoiseOptions off;
  off.white_noise = off.bias_random_walk = false;
  const auto imu = simulate_imu(traj, calib.imu, t, 0, off);
  const crvios::core::BodyState s0 = traj.state(start), s1 = traj.state(start + 10);
  test::NavState x;
  x.q = s0.q_w_b;
  x.v = s0.v_w_b;
  x.p = s0.p_w_b;
  const auto end = test::integrate_rk4(x, imu, 0, imu.size(), calib.imu.gravity_magnitude);
  const double e = (end.p - s1.p_w_b).norm();
  MESSAGE("RK4 over 10 s of replayed V1_02: position error " << e * 1e3 << " mm over " << (s1.p_w_b - s0.p_w_b).norm()
                                                             << " m");
  CHECK(e < 5e-3);
}

TEST_CASE("real EuRoC ground truth starts at rest") {
  for (const char* name : {"V1_02_medium.csv", "V2_01_easy.csv"}) {
    const std::string path = std::string(CRVIOS_SHARED_DATA_DIR) + "/euroc/groundtruth/" + name;
    if (!fs::exists(path)) {
      MESSAGE("SKIPPED: " << path << " not found");
      continue;
    }
    const GroundTruthInput input = read_ground_truth_input(path);
    const crvios::core::Trajectory traj = fit_ground_truth(input);
    const MotionStats s = measure_motion(traj, traj.t_begin(), std::min(traj.t_end(), input.times_s().back()));
    const std::string line = std::string(name) + ": " + to_string(s);
    MESSAGE(line);
    CHECK(s.stationary_start_s > 2.0);
  }
}
