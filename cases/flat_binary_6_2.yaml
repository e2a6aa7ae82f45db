# Paper section 6.2: binary lytag mixture (5.2 / 2.6 mm, 40 / 60 wt%) from a flat-bottomed hopper.
name: flat_binary_6_2
description: >
  Flat-bottomed cylinder filled flat to 0.77 m through a static blender, discharged at a controlled
  2.8e-3 m3/s. Paper: channel reaches the top in under 5.5 s; final stagnant zone reached between
  54.6 and 60 s (experiment: about 60 s); the outlet fines fraction drops quickly and the fines and
  coarse curves cross.
material: lytag_binary
geometry:
  cylinder_height_m: 0.77
  cylinder_diameter_m: 0.55
  cone_height_m: 0.0
  outlet_diameter_m: 0.075
mixture:
  species: [coarse, fine]
  diameters_m: [0.0052, 0.0026]
  weight_fractions: [0.4, 0.6]
  solid_density_kg_m3: 825.0   # the paper's Table 1 value
  max_packing_fraction: 0.66
  angle_of_repose_deg: 32.0
fill:
  surface: flat
  composition: compartments
  # Five segregation-tester compartments, axis to wall (fractions coarse, fine). The paper's
  # Fig 7a gives the profile only as a figure; its text says fines concentrate around the axis and
  # coarse particles roll to the wall (section 5). Assumed: a strongly segregated 2:1 fill, fines
  # 90 wt% at the axis and coarse the majority (60 wt%) in the outermost compartment, with the
  # ring-area-weighted mean equal to the 40/60 blend.
  compartment_weight_fractions:
    - [0.10, 0.90]
    - [0.18, 0.82]
    - [0.28, 0.72]
    - [0.36, 0.64]
    - [0.60444444444444, 0.39555555555556]
  composition_source: >
    Assumed (paper Fig 7a values are not in its text): fines-rich at the axis (90 wt% fines) to
    coarse-rich at the wall (60 wt% coarse in the outer compartment), mean over the
    cross-section 40/60 wt%.
discharge:
  mode: controlled
  flow_rate_m3_s: 2.8e-3
mesh:
  n_r: 14
  n_z: 20
report:
  boundary_times_s: [1, 2, 5, 10, 20, 30, 40, 50, 55, 60]
physics:
  coefficients: paper
  # Paper section 6.2 magnitudes (m2/s), coarse first.
  diffusion_m2_s: [4.0e-8, 1.0e-8]
  shear_segregation_m2_s: [1.0e-6, 1.0e-7]
  percolation_m2_s: [0.0, 1.0e-10]
