# The run module plays a profile: plugins (plugin_host), EuRoC input
# (dataset), evaluation against ground truth (eval), resources, profiles.
set(CRVIOS_MODULE_DEPS profile plugin_host dataset eval resources)
