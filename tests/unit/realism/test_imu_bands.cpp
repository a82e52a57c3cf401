// Band powers on signals of known spectrum.
#include <doctest/doctest.h>

#include "crvios/host/realism/imu_bands.hpp"
#include "crvios/host/sim/colored_noise.hpp"
#include "crvios/host/sim/rng.hpp"

#include <cmath>

using namespace crvios::realism;

TEST_CASE("white noise spreads its variance over the bands in proportion to their width") {
  crvios::sim::Rng rng(5);
  const double sigma = 0.3, rate = 200;
  std::vector<double> x(200 * 120);
  for (double& v : x) v = sigma * rng.gaussian();
  const auto p = band_powers(x, rate, default_bands());
  REQUIRE(p.size() == 3);
  const double total = p[0] + p[1] + p[2];
  CHECK(total == doctest::Approx(sigma * sigma).epsilon(0.03));
  CHECK(p[0] / total == doctest::Approx(0.05).epsilon(0.15));
  CHECK(p[1] / total == doctest::Approx(0.20).epsilon(0.08));
  CHECK(p[2] / total == doctest::Approx(0.75).epsilon(0.03));
}

TEST_CASE("a sinusoid puts A^2/2 into its band; a constant offset puts nothing") {
  const double rate = 200, a = 0.8;
  for (double f : {2.0, 11.3, 57.0}) {
    CAPTURE(f);
    std::vector<double> x(200 * 60);
    for (size_t k = 0; k < x.size(); ++k) x[k] = 5.0 + a * std::sin(2 * M_PI * f * static_cast<double>(k) / rate);
    const auto p = band_powers(x, rate, default_bands());
    const size_t in = f < 5 ? 0 : f < 25 ? 1 : 2;
    CHECK(p[in] == doctest::Approx(a * a / 2).epsilon(0.02));
    for (size_t b = 0; b < 3; ++b)
      if (b != in) CHECK(p[b] < 1e-3 * a * a);
  }
}

TEST_CASE("too short a signal has no power estimate") {
  const auto p = band_powers(std::vector<double>(100, 1.0), 200, default_bands());
  CHECK(p == std::vector<double>{0, 0, 0});
}

TEST_CASE("the simulator's coloured noise has the band powers it was asked for") {
  std::vector<crvios::sim::SpectralBand> spec(2);
  spec[0] = {5.0, 25.0, Eigen::Vector3d(1e-4, 2e-4, 0)};
  spec[1] = {80.0, 95.0, Eigen::Vector3d(3e-3, 0, 1e-3)};
  crvios::sim::Rng rng(21);
  const auto x = crvios::sim::colored_noise(200 * 100, 200, spec, rng);
  for (int axis = 0; axis < 3; ++axis) {
    CAPTURE(axis);
    std::vector<double> v;
    for (const auto& s : x) v.push_back(s[axis]);
    const auto p = band_powers(v, 200, {{0, 5}, {5, 25}, {25, 80}, {80, 95}, {95, 100.1}});
    CHECK(p[1] == doctest::Approx(20 * spec[0].psd[axis]).epsilon(0.1).scale(1e-6));
    CHECK(p[3] == doctest::Approx(15 * spec[1].psd[axis]).epsilon(0.1).scale(1e-6));
    // Outside the asked bands only window leakage.
    CHECK(p[0] < 0.02 * (p[1] + p[3]) + 1e-9);
    CHECK(p[2] < 0.02 * (p[1] + p[3]) + 1e-9);
  }
}
