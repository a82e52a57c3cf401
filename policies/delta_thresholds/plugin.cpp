// The delta_thresholds policy library.
#include "delta_thresholds.hpp"

CRVIOS_LIBRARY(crvios::sdk::policy_entry<crvios::policies::DeltaThresholds>(
    {"delta_thresholds", "CRVIOS core-usage thresholds", "1.0.0", "crvios",
     "From Delta = chi - chi_T (core usage of the estimator's core minus a target): drops frames above Delta_0, "
     "and at most every kappa_0_p frames lowers the estimator's online iterations (above Delta_1) and features "
     "(above Delta_2) in proportion to Delta, restoring them toward their initial values when Delta < 0 "
     "(CRVIOS Algorithm 1)."}))
