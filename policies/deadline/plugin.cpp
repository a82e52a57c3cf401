// The deadline policy library.
#include "deadline.hpp"

CRVIOS_LIBRARY(crvios::sdk::policy_entry<crvios::policies::Deadline>(
    {"deadline", "a pose on time every frame", "1.0.0", "crvios",
     "Acts on the frame in hand from the player's queue, the last pose's latency and the last frame's busy time: "
     "drops a stale or unaffordable frame, and moves the estimator's online levers (features, solve interval) "
     "straight to the setting whose learned cost fits the share of the core left, within a pose deadline and "
     "under chi_T; holds it while the load lasts and climbs back with hysteresis (crvios's extension beyond "
     "CRVIOS Algorithm 1)."}))
