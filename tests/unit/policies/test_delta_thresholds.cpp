#include <doctest/doctest.h>

#include <functional>
#include <memory>
#include <vector>

#include "delta_thresholds.hpp"
#include "harness.hpp"

using crvios::policies::DeltaThresholds;

namespace {

constexpr int64_t kFrameNs = 50000000;

std::unique_ptr<DeltaThresholds> make(std::initializer_list<std::pair<const char*, double>> params) {
  auto p = std::make_unique<DeltaThresholds>(test::config("{}"));
  for (const auto& [id, v] : params) REQUIRE(p->set_param(id, v) == CRVIOS_OK);
  return p;
}

struct Frame {
  bool dropped;
  uint32_t kappa_p;      ///< as seen by decide
  double lambda, phi;    ///< values after the frame
  std::string reason;
};

/// Runs `frames` frames through the host's chain with this policy alone,
/// chi(k) fed as a resource sample before frame k when it changes (like a
/// 1 Hz monitor would, only more often).
std::vector<Frame> drive(DeltaThresholds& p, test::Estimator& e, int frames, const std::function<double(int)>& chi,
                         uint32_t status = CRVIOS_TRACKING_OK) {
  test::LogicPolicy link(p, "delta_thresholds");
  test::Host host(e, {&link});
  host.status = status;
  host.start(e);
  std::vector<Frame> out;
  double last = -1;
  for (int k = 0; k < frames; ++k) {
    const int64_t t = k * kFrameNs;
    if (chi(k) != last) {
      host.chain.add_resource(test::chi_sample(t, chi(k)));
      last = chi(k);
    }
    const auto d = host.step(t);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    out.push_back({d.drop, d.kappa_p, e.value("backend.max_iterations"), e.value("frontend.max_features"),
                   d.answers[0].decision.reason});
  }
  return out;
}

std::vector<double> lambdas(const std::vector<Frame>& f) {
  std::vector<double> v;
  for (const auto& x : f) v.push_back(x.lambda);
  return v;
}
std::vector<double> phis(const std::vector<Frame>& f) {
  std::vector<double> v;
  for (const auto& x : f) v.push_back(x.phi);
  return v;
}

std::vector<int> drops(const std::vector<Frame>& f) {
  std::vector<int> k;
  for (size_t i = 0; i < f.size(); ++i)
    if (f[i].dropped) k.push_back(static_cast<int>(i));
  return k;
}

}  // namespace

TEST_CASE("delta: nothing happens before the first resource sample") {
  auto p = make({});
  test::Estimator e;
  test::Decision init;
  REQUIRE(p->on_start(e.context(), init.d) == CRVIOS_OK);
  test::Decision d;
  p->on_decide(test::frame_context(e, 0, 100, 100), d.d);
  CHECK(d.d.drop == 0);
  CHECK(d.d.change_count == 0);
  CHECK(d.reason() == "no resource sample yet");
}

TEST_CASE("delta: Delta > Delta_0 drops, with no drop within kappa_0_f frames after a drop") {
  // chi 95, chi_T 70: Delta 25 > 20. kappa_0_p huge: no parameter change.
  auto p = make({{"kappa_0_f", 2}, {"kappa_0_p", 10000}});
  test::Estimator e;
  const auto f = drive(*p, e, 12, [](int) { return 95.0; });
  // kappa_f starts at 0: frames 0,1,2 processed (kappa_f 0,1,2), 3 dropped, ...
  CHECK(drops(f) == std::vector<int>{3, 7, 11});
  CHECK(f[3].reason == "Delta 25 > Delta_0 20 and kappa_f 3 > 2: drop");
  // Delta = Delta_0 exactly does not drop.
  auto q = make({{"kappa_0_f", 0}, {"kappa_0_p", 10000}});
  CHECK(drops(drive(*q, e, 6, [](int) { return 90.0; })).empty());
}

TEST_CASE("delta: never drops while initializing") {
  auto p = make({{"kappa_0_f", 0}, {"kappa_0_p", 10000}});
  test::Estimator e;
  CHECK(drops(drive(*p, e, 8, [](int) { return 100.0; }, CRVIOS_TRACKING_INITIALIZING)).empty());
}

TEST_CASE("delta: parameters change only after kappa_0_p frames, in proportion to Delta") {
  // chi 80: Delta 10 (> Delta_1 3, > Delta_2 8, <= Delta_0 20). Initial
  // Lambda 10, Phi 200; gain 1: steps 10 % of the initial values.
  auto p = make({{"kappa_0_p", 5}});
  test::Estimator e;
  const auto f = drive(*p, e, 21, [](int) { return 80.0; });
  CHECK(drops(f).empty());
  // kappa_p counts processed frames: first > 5 at frame 6; the update
  // restarts it and frame 6 itself counts, so frame 7 sees 1 and the next
  // update is at frame 12 (Algorithm 1: kappa_p <- 0, then Increment).
  std::vector<uint32_t> kp;
  for (const auto& x : f) kp.push_back(x.kappa_p);
  CHECK(kp == std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 1, 2, 3, 4, 5, 6, 1, 2, 3, 4, 5, 6, 1, 2});
  CHECK(lambdas(f) == std::vector<double>{10, 10, 10, 10, 10, 10, 9, 9, 9, 9, 9, 9, 8, 8, 8, 8, 8, 8, 7, 7, 7});
  CHECK(phis(f) == std::vector<double>{200, 200, 200, 200, 200, 200, 180, 180, 180, 180, 180, 180,
                                       160, 160, 160, 160, 160, 160, 140, 140, 140});
  CHECK(f[6].reason == "Delta 10: reduce backend.max_iterations 10 -> 9 reduce frontend.max_features 200 -> 180");
}

TEST_CASE("delta: Delta_1 < |Delta| <= Delta_2 changes only the iterations") {
  auto p = make({{"kappa_0_p", 0}});
  test::Estimator e;
  const auto f = drive(*p, e, 3, [](int) { return 75.0; });  // Delta 5
  CHECK(f[1].lambda == 9);  // kappa_p 1 > 0 at frame 1
  CHECK(f[2].phi == 200);
  CHECK(f[2].lambda == 8);  // kappa_0_p 0: frame 1 counts after its update, frame 2 sees 1 > 0
}

TEST_CASE("delta: changes are clamped to max(declared min, min_fraction x initial)") {
  // Delta 20 with gain 3: steps of 60 % of the initial value.
  auto p = make({{"kappa_0_p", 0}, {"gain_features", 3}, {"gain_iterations", 3}, {"delta_0", 50}});
  test::Estimator e;
  const auto f = drive(*p, e, 8, [](int) { return 90.0; });
  CHECK(f[1].phi == 80);  // 200 - 120
  CHECK(f[1].lambda == 4);
  CHECK(f[2].phi == 60);  // floor 0.3 x 200
  CHECK(f[2].lambda == 3);
  CHECK(f[3].phi == 60);
  CHECK(f[3].lambda == 3);
  CHECK(f[7].phi == 60);
  CHECK(f[7].lambda == 3);
  // The declared minimum binds when it is higher.
  test::Estimator tight;
  tight.params[0] = test::param(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, 150, 400, 200, true, true);
  tight.reset_values();
  auto q = make({{"kappa_0_p", 0}, {"gain_features", 3}, {"delta_0", 50}});
  CHECK(drive(*q, tight, 3, [](int) { return 90.0; })[1].phi == 150);
}

TEST_CASE("delta: when resources free up, values return toward their initial values and never above") {
  auto p = make({{"kappa_0_p", 0}, {"delta_0", 50}});
  test::Estimator e;
  e.value("frontend.max_features") = 120;  // e.g. set by region_init before the first frame
  // 4 frames at Delta +20 (reduce), then Delta -30 (restore).
  const auto f = drive(*p, e, 12, [](int k) { return k < 4 ? 90.0 : 40.0; });
  // Steps 0.2 x 120 = 24 down to the floor 0.3 x 120 = 36, then 0.3 x 120 =
  // 36 up; Lambda 2 down (floor 3), 3 up; one update per frame from frame 1.
  CHECK(phis(f) == std::vector<double>{120, 96, 72, 48, 84, 120, 120, 120, 120, 120, 120, 120});
  CHECK(lambdas(f) == std::vector<double>{10, 8, 6, 4, 7, 10, 10, 10, 10, 10, 10, 10});
  CHECK(f[11].lambda == 10);
  CHECK(f[11].reason == "Delta -30: no change needed");
}

TEST_CASE("delta: only ONLINE parameters the estimator declares are touched") {
  test::Estimator e;
  e.params = test::msckf_params(/*iterations_online=*/false);
  e.reset_values();
  auto p = make({{"kappa_0_p", 0}});
  const auto f = drive(*p, e, 4, [](int) { return 85.0; });
  CHECK(f[3].lambda == 10);
  CHECK(phis(f) == std::vector<double>{200, 170, 140, 110});

  test::Estimator none;
  none.params = {test::param(CRVIOS_PARAM_FRONTEND_GRID_ROWS, 1, 10, 4, true, false)};
  none.reset_values();
  auto q = make({{"kappa_0_p", 0}});
  test::Decision init;
  const crvios_policy_context ctx = none.context();
  REQUIRE(q->on_start(ctx, init.d) == CRVIOS_OK);
  CHECK(init.reason() ==
        "adapts: backend.max_iterations (not declared: left alone) frontend.max_features (not declared: left alone)");
  test::LogicPolicy link(*q, "delta_thresholds");
  test::Host h2(none, {&link});
  for (int k = 0; k < 5; ++k) {
    h2.chain.add_resource(test::chi_sample(k, 85));
    CHECK(h2.step(k).answers[0].decision.changes.empty());
  }
}

TEST_CASE("delta: diagnostics carry the inputs of the decision") {
  auto p = make({{"kappa_0_p", 0}});
  test::Estimator e;
  test::Decision init;
  REQUIRE(p->on_start(e.context(), init.d) == CRVIOS_OK);
  p->on_resource(test::chi_sample(0, 64.5));
  test::Decision d;
  p->on_decide(test::frame_context(e, 0, 7, 3), d.d);
  CHECK(d.diag("chi") == 64.5);
  CHECK(d.diag("chi_T") == 70);
  CHECK(d.diag("delta") == doctest::Approx(-5.5));
  CHECK(d.diag("kappa_f") == 7);
  CHECK(d.diag("kappa_p") == 3);
  CHECK(d.diag("phi") == 200);
  CHECK(d.diag("lambda_initial") == 10);
}

TEST_CASE("delta: a config is refused with its path when too deep to parse, else when not empty") {
  const std::string deep = "{\"x\": " + std::string(100000, '[');
  CHECK_THROWS_WITH_AS(DeltaThresholds(test::config(deep.c_str())),
                       "delta_thresholds config /x/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 70)",
                       crvios::sdk::ConfigError);
  CHECK_THROWS_WITH_AS(DeltaThresholds(test::config(R"({"x": 1})")), doctest::Contains("takes no config"),
                       crvios::sdk::ConfigError);
}
