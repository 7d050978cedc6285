# The demo's shape and masses flown at 20 km ISA (docs/model.md §18).
preset: stratospheric
