# bench plays profiles through the run module (run_profile, PlayerObserver)
# and loads them with the profile module.
set(CRVIOS_MODULE_DEPS run profile)
