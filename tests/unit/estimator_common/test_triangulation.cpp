// Inverse-depth triangulation of the shared estimator code.
#include <crvios/common/triangulation/inverse_depth.hpp>
#include <crvios/core/geometry/so3.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <crvios/test_support/draws.hpp>

using namespace crvios::common;
using namespace crvios::core;


namespace {

// Stereo observations of p_w from a few poses of a camera pair with an 11 cm baseline.
std::vector<BearingObservation> observe(const Eigen::Vector3d& p_w, double noise, std::mt19937& rng, int poses) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<BearingObservation> obs;
  // Anchor: camera 0 of pose 0 at the origin looking along +z.
  for (int k = 0; k < poses; ++k) {
    const Eigen::Matrix3d R_w_c = Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d p_w_c(0.05 * k, 0.02 * k, 0.0);
    for (int cam = 0; cam < 2; ++cam) {
      const Eigen::Vector3d centre = p_w_c + R_w_c * Eigen::Vector3d(0.11 * cam, 0, 0);
      BearingObservation o;
      o.R_c_a = R_w_c.transpose();  // anchor frame == world here
      o.t_c_a = -R_w_c.transpose() * centre;
      const Eigen::Vector3d p_c = o.R_c_a * p_w + o.t_c_a;
      o.xy = p_c.head<2>() / p_c.z() + noise * crvios::test_support::draw2(N, rng);
      obs.push_back(o);
    }
  }
  return obs;
}

}  // namespace

TEST_CASE("triangulation: exact data is recovered, noisy data converges, bad geometry is refused") {
  std::mt19937 rng(11);
  const Eigen::Vector3d p(0.4, -0.3, 4.0);
  TriangulationResult exact = triangulate_inverse_depth(observe(p, 0.0, rng, 4));
  REQUIRE(exact.ok());
  CHECK((exact.p_a - p).norm() < 1e-8);

  // 1 px noise at f = 460: depth error within a few percent at 4 m with 15 cm of motion plus stereo.
  // The default gate (3 px) must accept every such point: 1 px per axis over
  // ten observations gives an RMS of about 1.3 px at the optimum.
  double worst = 0, mean_sq_rms_px = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const TriangulationResult r = triangulate_inverse_depth(observe(p, 1.0 / 460.0, rng, 5));
    INFO("status: " << static_cast<int>(r.status) << " rms " << r.rms_error * 460.0 << " px, iterations " << r.iterations);
    REQUIRE(r.ok());
    worst = std::max(worst, (r.p_a - p).norm());
    mean_sq_rms_px += std::pow(r.rms_error * 460.0, 2) / 50.0;
    CHECK(r.iterations <= 10);
    CHECK(r.rms_error < 3.0 / 460.0);
  }
  MESSAGE("worst triangulation error over 50 noisy trials: " << worst << " m at 4 m depth; mean squared RMS "
                                                             << mean_sq_rms_px << " px^2");
  CHECK(worst < 0.5);
  // At the least-squares optimum the residual has 20 - 3 degrees of freedom:
  // E[rms^2] = 2 * 17 / 20 px^2 = 1.7 px^2 (the sample mean has ~5 % spread).
  // A solver that stops short of the optimum leaves more.
  CHECK(mean_sq_rms_px == doctest::Approx(1.7).epsilon(0.2));

  // A point behind the cameras.
  TriangulationOptions opt;
  const TriangulationResult behind = triangulate_inverse_depth(observe(Eigen::Vector3d(0, 0, -3), 0.0, rng, 3), opt);
  CHECK_FALSE(behind.ok());
  // A gross outlier in one view breaks the reprojection check.
  auto obs = observe(p, 0.0, rng, 4);
  obs[3].xy += Eigen::Vector2d(0.05, -0.04);
  CHECK(triangulate_inverse_depth(obs, opt).status == TriangulationStatus::LargeError);
  // One observation is not enough.
  obs.resize(1);
  CHECK(triangulate_inverse_depth(obs, opt).status == TriangulationStatus::TooFewObservations);
  // The iteration cap is honoured.
  opt.max_iterations = 1;
  CHECK(triangulate_inverse_depth(observe(p, 1.0 / 460.0, rng, 5), opt).iterations <= 1);
}
