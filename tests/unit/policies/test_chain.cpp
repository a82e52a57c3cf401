// The host's policy chain with the real delta_thresholds: the two rules of
// Algorithm 1 the chain follows, as exact per-frame sequences: a dropped
// frame applies no change and adds nothing to kappa_p; kappa_p counts
// processed frames and restarts whenever the update branch runs, also when
// it changes nothing.
#include <doctest/doctest.h>

#include <functional>
#include <string>
#include <vector>

#include "delta_thresholds.hpp"
#include "harness.hpp"

using crvios::plugin_host::ChainDecision;
using crvios::plugin_host::FrameFate;
using crvios::policies::DeltaThresholds;

namespace {

constexpr int64_t kFrameNs = 50000000;

/// Per frame: 'P' processed / 'D' dropped, the counters decide saw, Lambda
/// after the frame, and what the chain made of it.
struct Sequence {
  std::string decisions;
  std::vector<uint32_t> kappa_f, kappa_p;
  std::vector<double> lambda;
  std::vector<ChainDecision> frames;
};

/// delta_thresholds (kappa_0_p 2, no drops of its own: Delta_0 50) after a
/// scripted policy standing for the agility dropper; chi(k) before frame k.
Sequence run(int frames, const std::function<double(int)>& chi, const std::function<bool(uint64_t)>& drops,
             const std::function<uint32_t(int)>& status = [](int) { return CRVIOS_TRACKING_OK; },
             double kappa_0_p = 2) {
  DeltaThresholds delta(test::config("{}"));
  REQUIRE(delta.set_param("kappa_0_p", kappa_0_p) == CRVIOS_OK);
  REQUIRE(delta.set_param("delta_0", 50) == CRVIOS_OK);
  test::ScriptedDropper agility(drops);
  test::LogicPolicy link(delta, "delta_thresholds");
  test::Estimator e;
  test::Host host(e, {&agility, &link});
  host.start(e);
  Sequence s;
  double last = -1;
  for (int k = 0; k < frames; ++k) {
    if (chi(k) != last) host.chain.add_resource(test::chi_sample(k * kFrameNs, last = chi(k)));
    host.status = status(k);
    s.frames.push_back(host.step(k * kFrameNs));
    const ChainDecision& d = s.frames.back();
    REQUIRE(d.answers[1].status == CRVIOS_OK);
    s.decisions += d.drop ? 'D' : 'P';
    s.kappa_f.push_back(d.kappa_f);
    s.kappa_p.push_back(d.kappa_p);
    s.lambda.push_back(e.value("backend.max_iterations"));
  }
  return s;
}

}  // namespace

TEST_CASE("chain: a dropped frame applies no change and adds nothing to kappa_p") {
  // chi 80: Delta 10 reduces Lambda by 1 at every update. Frames 3, 4 and 8
  // are dropped by the other policy while delta_thresholds asks to update.
  const Sequence s = run(13, [](int) { return 80.0; }, [](uint64_t k) { return k == 3 || k == 4 || k == 8; });
  CHECK(s.decisions == "PPPDDPPPDPPPP");
  CHECK(s.kappa_f == std::vector<uint32_t>{0, 1, 2, 3, 0, 0, 1, 2, 3, 0, 1, 2, 3});
  CHECK(s.kappa_p == std::vector<uint32_t>{0, 1, 2, 3, 3, 3, 1, 2, 3, 3, 1, 2, 3});
  CHECK(s.lambda == std::vector<double>{10, 10, 10, 10, 10, 9, 9, 9, 9, 8, 8, 8, 7});
  // At frame 3 delta_thresholds asked for Lambda 9: dropped, not applied.
  double asked = 0;
  CHECK(test::has_change(s.frames[3].answers[1].decision, "backend.max_iterations", &asked));
  CHECK(asked == 9);
  CHECK(s.frames[3].changes_applied == 0);
  CHECK(s.frames[3].changes.empty());
  CHECK_FALSE(s.frames[3].update);
  CHECK(s.frames[3].reason == "scripted");
  CHECK(s.frames[5].changes == "backend.max_iterations=9;frontend.max_features=180");
  CHECK(s.frames[5].update);
}

TEST_CASE("chain: the update branch restarts kappa_p also when it changes nothing") {
  // chi 71 (Delta 1, inside the dead band Delta_1 3) until frame 4, then 80.
  // At frame 3 the update branch runs (kappa_p 3 > 2) and leaves Lambda and
  // Phi: kappa_p restarts all the same, so the first change waits for
  // kappa_p 3 again, at frame 6 (not at frame 5, the first frame of chi 80).
  const Sequence s = run(10, [](int k) { return k < 5 ? 71.0 : 80.0; }, [](uint64_t) { return false; });
  CHECK(s.decisions == "PPPPPPPPPP");
  CHECK(s.kappa_p == std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 1, 2, 3});
  CHECK(s.lambda == std::vector<double>{10, 10, 10, 10, 10, 10, 9, 9, 9, 8});
  CHECK(s.frames[3].update);
  CHECK(s.frames[3].changes_applied == 0);
  CHECK(s.frames[3].answers[1].decision.reason == "Delta 1: no change needed");
}

TEST_CASE("chain: no drop while initializing; those frames are processed and their changes applied") {
  // The other policy drops frames 0..3; the estimator initializes until
  // frame 2. kappa_0_p 0: an update at every processed frame from frame 1.
  const Sequence s = run(4, [](int) { return 80.0; }, [](uint64_t k) { return k < 4; },
                         [](int k) { return k < 3 ? CRVIOS_TRACKING_INITIALIZING : CRVIOS_TRACKING_OK; }, 0);
  CHECK(s.decisions == "PPPD");
  CHECK(s.kappa_f == std::vector<uint32_t>{0, 1, 2, 3});
  CHECK(s.kappa_p == std::vector<uint32_t>{0, 1, 1, 1});
  CHECK(s.lambda == std::vector<double>{10, 9, 8, 8});
  CHECK(s.frames[0].drop_refused);
  CHECK(s.frames[0].reason == "drop refused while initializing (scripted)");
  CHECK(s.frames[1].reason ==
        "drop refused while initializing (scripted); delta_thresholds: Delta 10: reduce backend.max_iterations 10 -> "
        "9 reduce frontend.max_features 200 -> 180");
  CHECK_FALSE(s.frames[3].drop_refused);
}

TEST_CASE("chain: frames the estimator did not process add nothing to the counters") {
  DeltaThresholds delta(test::config("{}"));
  REQUIRE(delta.set_param("kappa_0_p", 10000) == CRVIOS_OK);
  test::LogicPolicy link(delta, "delta_thresholds");
  test::Estimator e;
  test::Host host(e, {&link});
  host.start(e);
  const FrameFate fates[] = {FrameFate::Processed, FrameFate::Refused, FrameFate::NotGiven, FrameFate::Processed,
                             FrameFate::Processed};
  std::vector<uint32_t> kappa_f, kappa_p;
  for (uint64_t k = 0; k < 5; ++k) {
    const ChainDecision d = host.chain.decide({static_cast<int64_t>(k) * kFrameNs, k, CRVIOS_TRACKING_OK, -1});
    kappa_f.push_back(d.kappa_f);
    kappa_p.push_back(d.kappa_p);
    host.chain.finish(d, fates[k]);
  }
  CHECK(kappa_f == std::vector<uint32_t>{0, 1, 1, 1, 2});
  CHECK(kappa_p == std::vector<uint32_t>{0, 1, 1, 1, 2});
}
