# parse_resource_settings (the "resources" section) belongs to the resources module.
set(CRVIOS_MODULE_DEPS resources)
