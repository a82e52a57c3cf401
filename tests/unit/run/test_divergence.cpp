// The divergence criteria on hand-made states: what is flagged, what is not.
#include <doctest/doctest.h>

#include <cmath>

#include "crvios/host/run/divergence.hpp"

using crvios::run::DivergenceDetector;

namespace {

constexpr int64_t kDt = 50'000'000;  // 20 Hz

crvios_state moving(double x, double vx) {
  crvios_state s{};
  s.struct_size = sizeof s;
  s.flags = CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID;
  s.p_w_i[0] = x;
  s.q_w_i[3] = 1;
  s.v_w_i[0] = vx;
  return s;
}

}  // namespace

TEST_CASE("a vehicle at 40 m/s is not diverged; a step beyond max_speed * dt + tolerance is") {
  DivergenceDetector d{crvios::profile::DivergenceSettings{}};
  for (int k = 0; k < 10; ++k) CHECK(!d.check(moving(2.0 * k, 40), k * kDt, static_cast<uint64_t>(k)));
  // 50 m/s * 0.05 s + 1 m = 3.5 m allowed from x = 18.
  CHECK(!d.check(moving(21.4, 40), 10 * kDt, 10));
  const auto jump = d.check(moving(25.0, 40), 11 * kDt, 11);
  REQUIRE(jump);
  CHECK(jump->criterion == "position_jump");
  CHECK(jump->t_ns == 11 * kDt);
  CHECK(jump->frame_index == 11);
  // The diverged pose is not the reference: the next plausible step is from 21.4.
  CHECK(!d.check(moving(23.4, 40), 12 * kDt, 12));
}

TEST_CASE("criteria apply only to the parts of the state flagged valid") {
  DivergenceDetector d{crvios::profile::DivergenceSettings{}};
  crvios_state s = moving(std::nan(""), 1e9);
  s.flags = 0;
  CHECK(!d.check(s, 0, 0));
  s.flags = CRVIOS_STATE_VELOCITY_VALID;
  s.p_w_i[0] = 0;
  REQUIRE(d.check(s, kDt, 1));
  CHECK(d.check(s, kDt, 1)->criterion == "speed");
  crvios_state c = moving(0, 0);
  c.flags |= CRVIOS_STATE_COVARIANCE_VALID;
  c.covariance_pose[0] = -1;
  REQUIRE(d.check(c, 2 * kDt, 2));
  CHECK(d.check(c, 2 * kDt, 2)->criterion == "covariance");
}

TEST_CASE("disabled, nothing is flagged; after restart the first pose is a new reference") {
  crvios::profile::DivergenceSettings off;
  off.enabled = false;
  DivergenceDetector quiet{off};
  CHECK(!quiet.check(moving(std::nan(""), 0), 0, 0));
  DivergenceDetector d{crvios::profile::DivergenceSettings{}};
  CHECK(!d.check(moving(0, 0), 0, 0));
  d.restart();
  CHECK(!d.check(moving(5000, 0), kDt, 1));
}
