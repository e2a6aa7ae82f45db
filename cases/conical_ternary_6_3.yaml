# Paper section 6.3: ternary lytag mixture (7.8 / 5.5 / 2.6 mm, 1/3 each) from a cylinder on a cone.
name: conical_ternary_6_3
description: >
  Cylinder (0.75 m, diameter 0.8 m) on a 0.65 m cone closing on a 0.075 m outlet, centrally filled
  with a heap at the angle of repose (32 deg), discharged at a controlled 1.4e-3 m3/s. Paper:
  channel reaches the top in under 35 s; final state at 360 s (experiment about 330 s); the outlet
  curves of the three sizes cross.
material: lytag_ternary
geometry:
  cylinder_height_m: 0.75
  cylinder_diameter_m: 0.80
  cone_height_m: 0.65
  outlet_diameter_m: 0.075
mixture:
  species: [coarse, intermediate, fine]
  diameters_m: [0.0078, 0.0055, 0.0026]
  weight_fractions: [0.33333333333333, 0.33333333333333, 0.33333333333334]
  solid_density_kg_m3: 825.0
  max_packing_fraction: 0.66
  angle_of_repose_deg: 32.0
fill:
  surface: heap
  composition: compartments
  # Five compartments, axis to wall (coarse, intermediate, fine). Paper Fig 10a is a figure only;
  # assumed: fines at the axis, coarse at the wall, intermediate nearly uniform (its segregation
  # coefficients are weak, paper section 6.3); ring-area-weighted mean 1/3 each.
  compartment_weight_fractions:
    - [0.20, 0.33, 0.47]
    - [0.26, 0.33, 0.41]
    - [0.31, 0.335, 0.355]
    - [0.36, 0.335, 0.305]
    - [0.36481481481481, 0.33259259259259, 0.30259259259260]
  composition_source: >
    Assumed (paper Fig 10a values are not in its text): fines-rich at the axis, coarse-rich at the
    wall, intermediate nearly uniform; ring-area-weighted mean 1/3 each.
discharge:
  mode: controlled
  flow_rate_m3_s: 1.4e-3
mesh:
  n_r: 18
  n_z: 70
report:
  boundary_times_s: [2, 5, 10, 20, 35, 60, 100, 150, 200, 250, 300, 360]
physics:
  coefficients: paper
  # Paper section 6.3 magnitudes (m2/s): coarse, intermediate, fine.
  diffusion_m2_s: [2.0e-8, 1.0e-10, 1.0e-8]
  shear_segregation_m2_s: [1.0e-6, 1.0e-10, 1.0e-7]
  percolation_m2_s: [0.0, 0.0, 1.0e-10]
