# The demo's shape and masses flown at 20 km ISA (model_spec.md §18).
preset: stratospheric
