# Quick end-to-end scene: the 6.2 flat-bottomed hopper, smaller and on a coarse mesh, with the
# segregation coefficients of the lytag_binary DEM cell (physics.coefficients: file). It is the
# scene of config/quick.yaml, which the end-to-end test (tests/test_end_to_end.py) runs with the
# quick DEM cells; not one of the paper's scenes, and its numbers are not compared with anything.
name: quick_binary_dem
description: >
  Half-size 6.2 hopper (0.385 m fill, 0.275 m diameter, 0.0375 m outlet) filled with the 40/60
  lytag blend, discharged at 0.5e-3 m3/s (the 6.2 rate scaled as outlet diameter^2.5, Beverloo), with
  the coefficients measured on the lytag_binary DEM cell.
material: lytag_binary
geometry:
  cylinder_height_m: 0.385
  cylinder_diameter_m: 0.275
  cone_height_m: 0.0
  outlet_diameter_m: 0.0375
mixture:
  species: [coarse, fine]        # as in dem/materials/lytag_binary.yaml
  diameters_m: [0.0052, 0.0026]
  weight_fractions: [0.4, 0.6]
  solid_density_kg_m3: 825.0
  max_packing_fraction: 0.66
  angle_of_repose_deg: 32.0
fill:
  surface: flat
  composition: uniform
discharge:
  mode: controlled
  flow_rate_m3_s: 0.5e-3
mesh:
  n_r: 8
  n_z: 12
physics:
  coefficients: file             # results/coefficients/lytag_binary.json
