// The estimator side of crvios.warm_start/1: the C struct checked and
// converted (common::plugin::warm_start_from_abi), and the prior sigmas an
// estimator with one sigma per block takes from it (start_sigmas).
#include <crvios/common/plugin/warm_start.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

using crvios::common::plugin::start_sigmas;
using crvios::common::plugin::warm_start_from_abi;

namespace {

crvios_warm_state valid_state() {
  crvios_warm_state s{};
  s.struct_size = sizeof s;
  s.t_ns = 1403715530000000000;
  s.p_w_i[0] = 1.0;
  s.p_w_i[1] = -2.0;
  s.p_w_i[2] = 0.5;
  s.q_w_i[2] = std::sin(0.25);  // yaw 0.5 rad
  s.q_w_i[3] = std::cos(0.25);
  s.v_w_i[0] = 0.7;
  s.bias_gyro[1] = 0.002;
  s.bias_accel[2] = -0.05;
  return s;
}

std::string refusal(const crvios_warm_state& s) {
  std::string error;
  CHECK_FALSE(warm_start_from_abi(s, error));
  return error;
}

}  // namespace

TEST_CASE("a valid warm state becomes the navigation state, in the ABI's conventions") {
  crvios_warm_state s = valid_state();
  std::string error;
  auto w = warm_start_from_abi(s, error);
  REQUIRE(w);
  CHECK(error.empty());
  CHECK(w->state.t_ns == s.t_ns);
  CHECK(w->state.p_w_i.isApprox(Eigen::Vector3d(1.0, -2.0, 0.5)));
  CHECK(w->state.q_w_i.w() == doctest::Approx(std::cos(0.25)));
  CHECK(w->state.q_w_i.z() == doctest::Approx(std::sin(0.25)));
  CHECK(w->state.v_w_i.x() == 0.7);
  CHECK(w->state.b_g.y() == 0.002);
  CHECK(w->state.b_a.z() == -0.05);
  CHECK_FALSE(w->covariance);
  // Without a covariance: a static start's sigmas.
  const crvios::common::StartSigmas d = start_sigmas(*w);
  CHECK(d.tilt == 0.02);
  CHECK(d.accel_bias == 0.1);

  for (int k = 0; k < 15; ++k) s.covariance[16 * k] = k < 6 ? 1e-6 : k < 9 ? 4e-4 : k < 12 ? 1e-12 : 100.0;
  s.covariance[15 * 6 + 7] = s.covariance[15 * 7 + 6] = 1e-5;
  s.flags = CRVIOS_WARM_START_COVARIANCE_VALID;
  w = warm_start_from_abi(s, error);
  REQUIRE(w);
  REQUIRE(w->covariance);
  CHECK((*w->covariance)(6, 7) == 1e-5);
  CHECK((*w->covariance)(14, 14) == 100.0);
  const crvios::common::StartSigmas c = start_sigmas(*w);
  CHECK(c.velocity == doctest::Approx(0.02));
  CHECK(c.tilt == doctest::Approx(0.002));     // clamped up: below what a window resolves
  CHECK(c.gyro_bias == doctest::Approx(1e-4));
  CHECK(c.accel_bias == doctest::Approx(0.5));  // clamped down
}

TEST_CASE("a bad warm state is refused with what is wrong") {
  crvios_warm_state s = valid_state();
  s.struct_size = 64;
  CHECK(refusal(s).find("struct_size 64") != std::string::npos);
  s = valid_state();
  s.q_w_i[3] *= 1.01;
  CHECK(refusal(s).find("expected a unit quaternion") != std::string::npos);
  s = valid_state();
  s.v_w_i[2] = std::numeric_limits<double>::infinity();
  CHECK(refusal(s).find("non-finite") != std::string::npos);
  s = valid_state();
  s.flags = CRVIOS_WARM_START_COVARIANCE_VALID;
  s.covariance[0] = -1.0;
  CHECK(refusal(s).find("non-negative diagonal") != std::string::npos);
  s.covariance[0] = 1.0;
  s.covariance[1] = 0.5;  // (0,1) without (1,0)
  CHECK(refusal(s).find("not symmetric") != std::string::npos);
  s.covariance[1] = std::nan("");
  CHECK(refusal(s).find("non-finite covariance") != std::string::npos);
  // An invalid covariance without the flag is not looked at.
  s.flags = 0;
  std::string error;
  CHECK(warm_start_from_abi(s, error));
}
