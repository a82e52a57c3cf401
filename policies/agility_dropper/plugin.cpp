// The agility_dropper policy library.
#include "agility_dropper.hpp"

CRVIOS_LIBRARY(crvios::sdk::policy_entry<crvios::policies::AgilityDropper>(
    {"agility_dropper", "CRVIOS agility-based frame dropping", "1.0.0", "crvios",
     "Drops a frame when the mean angular rate and mean linear acceleration over the last l_alpha IMU samples are "
     "both below thresholds and more than kappa_0_f frames were processed since the last drop; adapts the "
     "thresholds to keep the processed frames of the last l_I between two bounds (CRVIOS Algorithm 1)."}))
