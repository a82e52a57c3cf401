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

void start(DeltaThresholds& p, const test::Estimator& e) {
  test::Decision init;
  const crvios_policy_context ctx = e.context();
  REQUIRE(p.on_start(ctx, init.d) == CRVIOS_OK);
}

struct Frame {
  bool dropped;
  double lambda, phi;  ///< values after the frame
  std::string reason;
};

/// Runs frames with chi(k) fed as a resource sample before frame k when it
/// changes (like a 1 Hz monitor would, only more often).
std::vector<Frame> drive(DeltaThresholds& p, test::Host& host, test::Estimator& e, int frames,
                         const std::function<double(int)>& chi) {
  std::vector<Frame> out;
  double last = -1;
  for (int k = 0; k < frames; ++k) {
    const int64_t t = k * kFrameNs;
    if (chi(k) != last) {
      REQUIRE(p.on_resource(test::chi_sample(t, chi(k))) == CRVIOS_OK);
      last = chi(k);
    }
    test::Decision d;
    REQUIRE(p.on_decide(host.context(e, t), d.d) == CRVIOS_OK);
    host.finish(e, d, t);
    out.push_back({d.d.drop != 0, e.value(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS), e.value(CRVIOS_PARAM_FRONTEND_MAX_FEATURES),
                   d.reason()});
  }
  return out;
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
  start(*p, e);
  test::Host host;
  host.kappa_f = 100;
  host.kappa_p = 100;
  test::Decision d;
  p->on_decide(host.context(e, 0), d.d);
  CHECK(d.d.drop == 0);
  CHECK(d.d.change_count == 0);
  CHECK(d.reason() == "no resource sample yet");
}

TEST_CASE("delta: Delta > Delta_0 drops, with no drop within kappa_0_f frames after a drop") {
  // chi 95, chi_T 70: Delta 25 > 20. kappa_0_p huge: no parameter change.
  auto p = make({{"kappa_0_f", 2}, {"kappa_0_p", 10000}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  const auto f = drive(*p, host, e, 12, [](int) { return 95.0; });
  // kappa_f starts at 0: frames 0,1,2 processed (kappa_f 0,1,2), 3 dropped, ...
  CHECK(drops(f) == std::vector<int>{3, 7, 11});
  CHECK(f[3].reason == "Delta 25 > Delta_0 20 and kappa_f 3 > 2: drop");
  // Delta = Delta_0 exactly does not drop.
  auto q = make({{"kappa_0_f", 0}, {"kappa_0_p", 10000}});
  start(*q, e);
  test::Host h2;
  CHECK(drops(drive(*q, h2, e, 6, [](int) { return 90.0; })).empty());
}

TEST_CASE("delta: never drops while initializing") {
  auto p = make({{"kappa_0_f", 0}, {"kappa_0_p", 10000}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  host.status = CRVIOS_TRACKING_INITIALIZING;
  CHECK(drops(drive(*p, host, e, 8, [](int) { return 100.0; })).empty());
}

TEST_CASE("delta: parameters change only after kappa_0_p frames, in proportion to Delta") {
  // chi 80: Delta 10 (> Delta_1 3, > Delta_2 8, <= Delta_0 20). Initial
  // Lambda 10, Phi 200; gain 1: steps 10 % of the initial values.
  auto p = make({{"kappa_0_p", 5}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  const auto f = drive(*p, host, e, 21, [](int) { return 80.0; });
  CHECK(drops(f).empty());
  // kappa_p 0,1,...: first > 5 at frame 6; 0 again at frame 7, so next at 13.
  for (int k = 0; k < 6; ++k) CHECK(f[k].lambda == 10);
  CHECK(f[6].lambda == 9);
  CHECK(f[6].phi == 180);
  CHECK(f[6].reason == "Delta 10: reduce backend.max_iterations 10 -> 9 reduce frontend.max_features 200 -> 180");
  for (int k = 7; k < 13; ++k) CHECK(f[k].phi == 180);
  CHECK(f[13].lambda == 8);
  CHECK(f[13].phi == 160);
  CHECK(f[19].phi == 160);
  CHECK(f[20].phi == 140);
}

TEST_CASE("delta: Delta_1 < |Delta| <= Delta_2 changes only the iterations") {
  auto p = make({{"kappa_0_p", 0}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  const auto f = drive(*p, host, e, 3, [](int) { return 75.0; });  // Delta 5
  CHECK(f[1].lambda == 9);  // kappa_p 1 > 0 at frame 1
  CHECK(f[2].phi == 200);
  CHECK(f[2].lambda == 9);  // kappa_p was reset by the change at frame 1
}

TEST_CASE("delta: changes are clamped to max(declared min, min_fraction x initial)") {
  // Delta 20 with gain 3: steps of 60 % of the initial value.
  auto p = make({{"kappa_0_p", 0}, {"gain_features", 3}, {"gain_iterations", 3}, {"delta_0", 50}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  const auto f = drive(*p, host, e, 8, [](int) { return 90.0; });
  CHECK(f[1].phi == 80);  // 200 - 120
  CHECK(f[1].lambda == 4);
  CHECK(f[3].phi == 60);  // floor 0.3 x 200
  CHECK(f[3].lambda == 3);
  CHECK(f[7].phi == 60);
  CHECK(f[7].lambda == 3);
  // The declared minimum binds when it is higher.
  test::Estimator tight;
  tight.params[0] = test::param(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, 150, 400, 200, true, true);
  tight.reset_values();
  auto q = make({{"kappa_0_p", 0}, {"gain_features", 3}, {"delta_0", 50}});
  start(*q, tight);
  test::Host h2;
  CHECK(drive(*q, h2, tight, 3, [](int) { return 90.0; })[1].phi == 150);
}

TEST_CASE("delta: when resources free up, values return toward their initial values and never above") {
  auto p = make({{"kappa_0_p", 0}, {"delta_0", 50}});
  test::Estimator e;
  e.value(CRVIOS_PARAM_FRONTEND_MAX_FEATURES) = 120;  // e.g. set by region_init before the first frame
  start(*p, e);
  test::Host host;
  // 4 frames at Delta +20 (reduce), then Delta -30 (restore).
  const auto f = drive(*p, host, e, 12, [](int k) { return k < 4 ? 90.0 : 40.0; });
  CHECK(f[1].phi == 96);  // 120 - 0.2 x 120
  CHECK(f[1].lambda == 8);
  CHECK(f[3].phi == 72);
  CHECK(f[3].lambda == 6);
  CHECK(f[5].phi == 108);  // 72 + 0.3 x 120
  CHECK(f[5].lambda == 9);
  CHECK(f[7].phi == 120);  // 144 capped at the initial 120
  CHECK(f[7].lambda == 10);
  CHECK(f[11].phi == 120);
  CHECK(f[11].lambda == 10);
  CHECK(f[11].reason == "Delta -30: no change needed");
}

TEST_CASE("delta: only ONLINE parameters the estimator declares are touched") {
  test::Estimator e;
  e.params = test::msckf_params(/*iterations_online=*/false);
  e.reset_values();
  auto p = make({{"kappa_0_p", 0}});
  start(*p, e);
  test::Host host;
  const auto f = drive(*p, host, e, 4, [](int) { return 85.0; });
  CHECK(f[3].lambda == 10);
  CHECK(f[1].phi == 170);

  test::Estimator none;
  none.params = {test::param(CRVIOS_PARAM_FRONTEND_GRID_ROWS, 1, 10, 4, true, false)};
  none.reset_values();
  auto q = make({{"kappa_0_p", 0}});
  test::Decision init;
  const crvios_policy_context ctx = none.context();
  REQUIRE(q->on_start(ctx, init.d) == CRVIOS_OK);
  CHECK(init.reason() ==
        "adapts: backend.max_iterations (not declared: left alone) frontend.max_features (not declared: left alone)");
  test::Host h2;
  for (int k = 0; k < 5; ++k) {
    test::Decision d;
    q->on_resource(test::chi_sample(k, 85));
    q->on_decide(h2.context(none, k), d.d);
    CHECK(d.d.change_count == 0);
    h2.finish(none, d, k);
  }
}

TEST_CASE("delta: diagnostics carry the inputs of the decision") {
  auto p = make({{"kappa_0_p", 0}});
  test::Estimator e;
  start(*p, e);
  test::Host host;
  host.kappa_p = 3;
  host.kappa_f = 7;
  p->on_resource(test::chi_sample(0, 64.5));
  test::Decision d;
  p->on_decide(host.context(e, 0), d.d);
  CHECK(d.diag("chi") == 64.5);
  CHECK(d.diag("chi_T") == 70);
  CHECK(d.diag("delta") == doctest::Approx(-5.5));
  CHECK(d.diag("kappa_f") == 7);
  CHECK(d.diag("kappa_p") == 3);
  CHECK(d.diag("phi") == 200);
  CHECK(d.diag("lambda_initial") == 10);
}
