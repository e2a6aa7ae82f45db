# Default configuration of the pipeline (override with --config key=value).
# scenes: case files cases/<scene>.yaml run by the continuum stage
scenes:
  - consistency_6_1
  - flat_binary_6_2
  - conical_ternary_6_3
# materials: DEM material files dem/materials/<material>.yaml run by the DEM and coefficients stages
materials:
  - polypropylene
  - lytag_binary
  - lytag_ternary
  - glass_beads
# dem_size: "default" (coefficients converge; minutes per material) or "quick" (tests; seconds)
dem_size: default
