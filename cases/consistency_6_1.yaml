# Paper section 6.1: consistency test against Nedderman's modified kinematic model, for Watson's
# core-flow discharge of mono-sized polypropylene from a flat-bottomed cylinder (paper Table 1).
name: consistency_6_1
description: >
  Flat-bottomed cylinder filled flat to the top with 5 mm polypropylene, discharged at a controlled
  0.98e-3 m3/s. Paper: channel reaches the top in under 23 s; discharge ends at 249.8 s (Nedderman)
  / 250 s (PHYSICA); flowing-zone width at half height (0.47 m) tracked for t <= 160 s.
material: polypropylene
geometry:
  cylinder_height_m: 0.94
  cylinder_diameter_m: 0.65
  cone_height_m: 0.0
  outlet_diameter_m: 0.065
mixture:
  species: [mono]
  diameters_m: [0.005]
  weight_fractions: [1.0]
  solid_density_kg_m3: 900.0
  max_packing_fraction: 0.66
  angle_of_repose_deg: 34.0
fill:
  surface: flat
discharge:
  mode: controlled
  flow_rate_m3_s: 0.98e-3
mesh:
  n_r: 14
  n_z: 40
report:
  boundary_times_s: [5, 10, 20, 40, 60, 80, 120, 160, 200, 250]
  width_height_m: 0.47
physics:
  segregation: false   # a single species: no segregation (paper: coefficients taken as 0)
