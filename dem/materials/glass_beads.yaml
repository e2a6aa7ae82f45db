# A material a user might bring: a binary mixture of soda-lime glass beads, 2:1 size ratio.
# Units: SI (kg, m, s, Pa). Schema and allowed ranges: dem/material_file.py.
name: glass_beads
description: >
  Soda-lime glass beads 4 mm and 2 mm, 50/50 wt%. Smooth, nearly elastic spheres: low friction,
  high restitution, almost no rolling resistance. Not one of the paper's materials.
solid_density_kg_m3: 2500.0
# Softened Young's modulus (real glass ~63 GPa). Denser grains load contacts no harder at a given
# pressure, so the same 5 MPa keeps mean overlaps at ~0.8 % d at 1 kPa (see lytag_binary.yaml).
youngs_modulus_Pa: 5.0e6
poisson_ratio: 0.22
restitution: 0.9
friction: 0.25
rolling_friction: 0.01
species:
  - {name: coarse, diameter_m: 4.0e-3, weight_fraction: 0.5}
  - {name: fine, diameter_m: 2.0e-3, weight_fraction: 0.5}
conditions:
  pressure_Pa: 1000.0     # same flowing-zone stress as the paper's hoppers
  # nominal 2U/gap = 30 1/s, I ~ 0.14 (see lytag_binary.yaml); quick cell: core 35.2 1/s, halves
  # 34.9 / 35.4 1/s, tau/p = 0.418 (measured; at 20 1/s the quick cell's halves differed by 17 %)
  wall_speed_m_s: 0.75
  gap_m: 0.05             # ~12 coarse diameters
  particle_count: 3000
  quick_gap_m: 0.05        # quick size: the default gap in a narrower box (fewer grains)
  quick_particle_count: 1200
  gravity_m_s2: 9.81
  gravity_tilt_friction: 0.42  # tau/p of the plain cell (quick, 30 1/s: 0.418); dem/deck.py
  gradient_accel_m_s2: 0.67  # rho_b a gap / p ~ 0.05 with rho_b ~ 1500 kg/m3; see lytag_binary.yaml
  seed: 10039
