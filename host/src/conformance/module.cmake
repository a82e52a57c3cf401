set(CRVIOS_MODULE_DEPS plugin_host)
