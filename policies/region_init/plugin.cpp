// The region_init policy library.
#include "region_init.hpp"

CRVIOS_LIBRARY(crvios::sdk::policy_entry<crvios::policies::RegionInit>(
    {"region_init", "CRVIOS region-based initial parameters", "1.0.0", "crvios",
     "Classifies the CPU (cores, nu_max) into the paper's regions R1/R2/R3 and sets the estimator's initial "
     "parameters (features, iterations, windows, grid) from per-estimator polynomial tables in nu_max given "
     "in its config; acts only at start."}))
