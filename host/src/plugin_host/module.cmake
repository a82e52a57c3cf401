# plugin_host uses only core (Calibration for throw-away estimators).
set(CRVIOS_MODULE_DEPS "")
