#include "test_support.hpp"

#include <crvios/optimization/imu_preintegration.hpp>

#include <doctest/doctest.h>

#include <cstdio>

using namespace crvios;
using namespace crvios::optimization;
using optimization::test::SinusoidTrajectory;

namespace {

ImuNoise small_noise() {
  ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.accel_noise_density = 2.0e-3;
  n.gyro_random_walk = 1.9e-5;
  n.accel_random_walk = 3.0e-3;
  return n;
}

ImuPreintegration integrate(const std::vector<common::ImuMeasurement>& samples, const ImuBias& bias,
                            const ImuNoise& noise = small_noise()) {
  ImuPreintegration pre(noise, bias);
  for (const auto& s : samples) pre.add(s);
  return pre;
}

struct DeltaError {
  double theta, v, p;
};

DeltaError difference(const ImuDelta& a, const ImuDelta& b) {
  return {core::log_quat(a.q.conjugate() * b.q).norm(), (a.v - b.v).norm(), (a.p - b.p).norm()};
}

/// The exact preintegrated measurements of the trajectory over [t0, t1].
ImuDelta exact_delta(const SinusoidTrajectory& traj, double t0, double t1) {
  const double dt = t1 - t0;
  const Eigen::Quaterniond q0 = traj.q_w_b(t0);
  ImuDelta d;
  d.q = q0.conjugate() * traj.q_w_b(t1);
  d.v = q0.conjugate() * (traj.v_w_b(t1) - traj.v_w_b(t0) - traj.g_w * dt);
  d.p = q0.conjugate() * (traj.p_w_b(t1) - traj.p_w_b(t0) - traj.v_w_b(t0) * dt - 0.5 * traj.g_w * dt * dt);
  return d;
}

std::vector<common::ImuMeasurement> with_bias(std::vector<common::ImuMeasurement> samples, const ImuBias& b) {
  for (auto& s : samples) {
    s.gyro += b.gyro;
    s.accel += b.accel;
  }
  return samples;
}

}  // namespace

TEST_CASE("preintegration reproduces a known smooth trajectory, second order in the IMU period") {
  const SinusoidTrajectory traj;
  const double t0 = 0.3, t1 = 1.3;
  const ImuDelta truth = exact_delta(traj, t0, t1);
  const ImuPreintegration at_1k = integrate(traj.samples(t0, t1, 1000.0), ImuBias{});
  const ImuPreintegration at_2k = integrate(traj.samples(t0, t1, 2000.0), ImuBias{});
  const DeltaError e1 = difference(at_1k.delta(), truth);
  const DeltaError e2 = difference(at_2k.delta(), truth);
  std::printf("preintegration vs exact over 1 s: 1 kHz theta %.2e rad v %.2e m/s p %.2e m; 2 kHz %.2e %.2e %.2e\n",
              e1.theta, e1.v, e1.p, e2.theta, e2.v, e2.p);
  CHECK(at_1k.dt() == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(at_1k.step_count() == 1000);
  // The motion is strong (|v| ~ 1.5 m/s, |w| ~ 1 rad/s, dp ~ 6 m with gravity).
  CHECK(e1.theta < 2e-6);
  CHECK(e1.v < 2e-5);
  CHECK(e1.p < 2e-5);
  // Midpoint integration: halving the period divides the error by ~4.
  CHECK(e2.theta < 0.3 * e1.theta);
  CHECK(e2.v < 0.3 * e1.v);
  CHECK(e2.p < 0.3 * e1.p);
}

TEST_CASE("first-order bias correction agrees with repropagation to second order in the bias change") {
  const SinusoidTrajectory traj;
  ImuBias true_bias;
  true_bias.gyro = {0.01, -0.02, 0.015};
  true_bias.accel = {0.1, -0.05, 0.08};
  const auto samples = with_bias(traj.samples(0.0, 1.0, 400.0), true_bias);
  const ImuPreintegration at_zero = integrate(samples, ImuBias{});

  double previous = 0.0;
  for (const double scale : {1.0, 0.5, 0.25}) {
    ImuBias b;
    b.gyro = scale * true_bias.gyro;
    b.accel = scale * true_bias.accel;
    ImuPreintegration repropagated = at_zero;
    repropagated.repropagate(b);
    const DeltaError change = difference(at_zero.delta(), repropagated.delta());
    const DeltaError e = difference(at_zero.corrected(b), repropagated.delta());
    std::printf("bias scale %.2f: correction error theta %.2e v %.2e p %.2e (change %.2e %.2e %.2e)\n", scale,
                e.theta, e.v, e.p, change.theta, change.v, change.p);
    CHECK(e.theta < 0.02 * change.theta);
    CHECK(e.v < 0.02 * change.v);
    CHECK(e.p < 0.02 * change.p);
    const double total = e.theta + e.v + e.p;
    if (previous > 0.0) CHECK(total < 0.3 * previous);
    previous = total;
  }

  // Repropagated at the true bias, the measurements are those of the
  // trajectory again.
  ImuPreintegration at_truth = at_zero;
  at_truth.repropagate(true_bias);
  const DeltaError e = difference(at_truth.delta(), exact_delta(traj, 0.0, 1.0));
  CHECK(e.theta < 1e-5);
  CHECK(e.v < 1e-4);
  CHECK(e.p < 1e-4);
}

TEST_CASE("repropagation happens only when the bias moves beyond the thresholds") {
  const SinusoidTrajectory traj;
  ImuPreintegration pre = integrate(traj.samples(0.0, 0.2, 200.0), ImuBias{});
  ImuBias near;
  near.gyro = {0.001, 0.0, 0.0};
  near.accel = {0.0, 0.01, 0.0};
  CHECK_FALSE(pre.repropagate_if_far(near, 0.002, 0.02));
  CHECK(pre.linearization_bias().gyro.isZero());
  ImuBias far = near;
  far.accel = {0.0, 0.05, 0.0};
  const ImuDelta corrected = pre.corrected(far);
  CHECK(pre.repropagate_if_far(far, 0.002, 0.02));
  CHECK(pre.linearization_bias().accel.isApprox(far.accel));
  // Now linearized at `far`: no correction left to apply.
  const DeltaError e = difference(pre.corrected(far), pre.delta());
  CHECK(e.theta + e.v + e.p == doctest::Approx(0.0));
  const DeltaError moved = difference(pre.delta(), corrected);
  CHECK(moved.v < 1e-6);
}

TEST_CASE("covariance of the 15-dim error matches a Monte Carlo estimate") {
  const SinusoidTrajectory traj;
  ImuNoise noise;
  noise.gyro_noise_density = 0.01;
  noise.accel_noise_density = 0.1;
  noise.gyro_random_walk = 0.005;
  noise.accel_random_walk = 0.05;
  const double rate = 200.0, h = 1.0 / rate;
  ImuBias b_i;
  b_i.gyro = {0.002, -0.001, 0.003};
  b_i.accel = {0.05, 0.02, -0.04};
  const auto exact = traj.samples(0.0, 0.5, rate);
  const ImuPreintegration reference = integrate(with_bias(exact, b_i), b_i, noise);
  const Eigen::Matrix<double, 15, 15> P = reference.covariance();
  const Eigen::Matrix<double, 15, 15> P_inv = P.inverse();

  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const auto gaussian = [&](double sigma) -> Eigen::Vector3d { const double z = n01(rng), y = n01(rng), x = n01(rng);  // one order under every compiler
    return Eigen::Vector3d(x, y, z) * sigma; };
  const int runs = 400;
  Eigen::Matrix<double, 15, 15> sample_cov = Eigen::Matrix<double, 15, 15>::Zero();
  double nees = 0.0;
  for (int run = 0; run < runs; ++run) {
    // The bias is a random walk sampled at the IMU instants; each sample
    // carries the bias of its instant and white noise of density sigma.
    ImuBias b = b_i;
    std::vector<common::ImuMeasurement> noisy = exact;
    for (std::size_t k = 0; k < noisy.size(); ++k) {
      if (k > 0) {
        b.gyro += gaussian(noise.gyro_random_walk * std::sqrt(h));
        b.accel += gaussian(noise.accel_random_walk * std::sqrt(h));
      }
      noisy[k].gyro += b.gyro + gaussian(noise.gyro_noise_density / std::sqrt(h));
      noisy[k].accel += b.accel + gaussian(noise.accel_noise_density / std::sqrt(h));
    }
    const ImuPreintegration est = integrate(noisy, b_i, noise);
    // Errors as truth [-] estimate, the reference being the noise-free
    // integration at the true (constant) bias.
    Eigen::Matrix<double, 15, 1> e;
    e.segment<3>(ImuPreintegration::kP) = reference.delta().p - est.delta().p;
    e.segment<3>(ImuPreintegration::kTheta) = core::log_quat(est.delta().q.conjugate() * reference.delta().q);
    e.segment<3>(ImuPreintegration::kV) = reference.delta().v - est.delta().v;
    e.segment<3>(ImuPreintegration::kBg) = b.gyro - b_i.gyro;
    e.segment<3>(ImuPreintegration::kBa) = b.accel - b_i.accel;
    sample_cov += e * e.transpose();
    nees += e.dot(P_inv * e);
  }
  sample_cov /= runs;
  nees /= runs;
  const Eigen::Matrix<double, 15, 1> ratio = sample_cov.diagonal().cwiseQuotient(P.diagonal());
  std::printf("Monte Carlo (%d runs): mean NEES %.2f (15 expected); variance ratios MC/model min %.2f max %.2f\n",
              runs, nees, ratio.minCoeff(), ratio.maxCoeff());
  // 400 runs: the mean NEES has a standard deviation of sqrt(30/400) = 0.27,
  // each variance ratio one of sqrt(2/400) = 0.07.
  CHECK(nees == doctest::Approx(15.0).epsilon(0.1));
  CHECK(ratio.minCoeff() > 0.7);
  CHECK(ratio.maxCoeff() < 1.4);
  // Off-diagonal structure too: the correlation of position and velocity
  // errors along x (strong, from the double integration).
  const double model_corr = P(0, 6) / std::sqrt(P(0, 0) * P(6, 6));
  const double mc_corr = sample_cov(0, 6) / std::sqrt(sample_cov(0, 0) * sample_cov(6, 6));
  std::printf("corr(p_x, v_x): model %.3f, Monte Carlo %.3f\n", model_corr, mc_corr);
  CHECK(mc_corr == doctest::Approx(model_corr).epsilon(0.15));
}

TEST_CASE("preintegrate() interpolates the interval ends and validates its input") {
  const SinusoidTrajectory traj;
  const auto samples = traj.samples(0.0, 1.0, 100.0);
  const int64_t t0 = 105'000'000, t1 = 455'000'000;  // between samples
  const ImuPreintegration pre = preintegrate(samples, t0, t1, small_noise(), ImuBias{});
  CHECK(pre.start_ns() == t0);
  CHECK(pre.end_ns() == t1);
  CHECK(pre.dt() == doctest::Approx(0.35).epsilon(1e-12));
  CHECK(pre.step_count() == 36);  // 35 inner samples, two interpolated ends
  const DeltaError e = difference(pre.delta(), exact_delta(traj, 0.105, 0.455));
  // Coarse (100 Hz, linear interpolation at the ends) but close.
  CHECK(e.theta < 1e-3);
  CHECK(e.v < 1e-2);
  const ImuPreintegration on_samples = preintegrate(samples, 100'000'000, 400'000'000, small_noise(), ImuBias{});
  CHECK(on_samples.step_count() == 30);

  CHECK_THROWS_AS(preintegrate(samples, t1, t0, small_noise(), ImuBias{}), std::invalid_argument);
  CHECK_THROWS_AS(preintegrate(samples, 0, 2'000'000'000, small_noise(), ImuBias{}), std::invalid_argument);
  ImuNoise zero = small_noise();
  zero.accel_random_walk = 0.0;
  CHECK_THROWS_AS(ImuPreintegration(zero, ImuBias{}), std::invalid_argument);
  ImuPreintegration empty(small_noise(), ImuBias{});
  empty.add(samples[0]);
  CHECK_THROWS_AS(empty.sqrt_information(), std::logic_error);
  CHECK_THROWS_AS(empty.add(samples[0]), std::invalid_argument);
  // S^T S is the information matrix.
  const Eigen::Matrix<double, 15, 15> S = pre.sqrt_information();
  const Eigen::Matrix<double, 15, 15> product = S.transpose() * S * pre.covariance();
  CHECK((product - Eigen::Matrix<double, 15, 15>::Identity()).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("propagate_to: backward undoes forward; a shortfall is bridged by holding the nearest sample") {
  const ImuNoise noise{1.7e-4, 2.0e-3, 1.9e-5, 3.0e-3};
  const Eigen::Vector3d g_w(0.0, 0.0, -9.81);
  std::vector<common::ImuMeasurement> samples;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.005 * k;
    samples.push_back({static_cast<int64_t>(k) * 5'000'000,
                       Eigen::Vector3d(0.3 * std::sin(3.0 * t), 0.2, -0.1 * t),
                       Eigen::Vector3d(0.5 + std::cos(2.0 * t), -0.2, 9.7)});
  }
  common::NavState start;
  start.t_ns = 30'000'000;
  start.q_w_i = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  start.p_w_i = Eigen::Vector3d(1.0, -2.0, 0.5);
  start.v_w_i = Eigen::Vector3d(0.4, 0.1, -0.2);
  start.b_g = Eigen::Vector3d(0.01, -0.02, 0.005);
  start.b_a = Eigen::Vector3d(0.05, 0.0, -0.03);
  const common::NavState ahead = propagate_to(start, samples, 137'000'000, noise, g_w);
  CHECK(ahead.t_ns == 137'000'000);
  CHECK((ahead.p_w_i - start.p_w_i).norm() > 0.01);
  const common::NavState back = propagate_to(ahead, samples, start.t_ns, noise, g_w);
  CHECK(back.t_ns == start.t_ns);
  CHECK((back.p_w_i - start.p_w_i).norm() < 1e-9);
  CHECK((back.v_w_i - start.v_w_i).norm() < 1e-9);
  CHECK(back.q_w_i.angularDistance(start.q_w_i) < 1e-9);
  // The same time: the state itself.
  CHECK((propagate_to(start, samples, start.t_ns, noise, g_w).p_w_i - start.p_w_i).norm() == 0.0);
  // Past the newest sample (0.2 s): the last sample is held.
  const auto bridged = preintegrate_bridged(samples, 190'000'000, 220'000'000, noise, {});
  REQUIRE(bridged);
  CHECK(bridged->dt() == doctest::Approx(0.03));
  CHECK(preintegrate_bridged({}, 0, 1, noise, {}) == nullptr);
}
