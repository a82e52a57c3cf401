# sim-compare reads both sequences with the dataset reader and derives the
# IMU from ground truth with the simulator's spline fit and IMU model.
set(CRVIOS_MODULE_DEPS dataset sim)
