"""Tools that build and check the FMUs (registry, staging and packing, modelDescription,
validation); they run in railcosim's environment and are never packed into an FMU."""
