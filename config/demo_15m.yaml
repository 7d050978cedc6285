# The paper's demo aerostat (docs/model.md §12). Any field of aerostat_ros.model.params.AerostatParams may
# be set here; floats are written as floats. Unknown keys and impossible values are rejected by name.
preset: demo_15m
nacelle_mass_kg: 150.0
sling_length_m: 1.0
