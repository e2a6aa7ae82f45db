# Mono-sized polypropylene pellets of the paper's consistency test (section 6.1).
# Units: SI (kg, m, s, Pa). Schema and allowed ranges: dem/material_file.py.
name: polypropylene
description: >
  Polypropylene pellets, 5 mm, solid density 900 kg/m3 (Table 1 of the paper). Smooth polymer
  surface: moderate friction; lenticular pellet shape represented by mild rolling resistance.
solid_density_kg_m3: 900.0
# Softened Young's modulus (real PP ~1.5 GPa): mean overlap ~0.8 % d at 1 kPa, see lytag_binary.yaml.
youngs_modulus_Pa: 5.0e6
poisson_ratio: 0.4
restitution: 0.6
friction: 0.35
rolling_friction: 0.05
species:
  - {name: mono, diameter_m: 5.0e-3, weight_fraction: 1.0}
conditions:
  # 0.65 m flat-bottomed hopper, 0.94 m fill: Janssen stress at mid-height ~ 2 kPa
  # (rho_b ~ 540 kg/m3, mu_w K ~ 0.16, z ~ 0.47 m); flowing
  # core partly unloaded, so 1 kPa.
  pressure_Pa: 1000.0
  wall_speed_m_s: 0.9     # nominal 2U/gap = 30 1/s, I ~ 0.14 (dense regime); see lytag_binary.yaml
  gap_m: 0.06             # 12 diameters
  particle_count: 1500
  quick_gap_m: 0.06        # quick size: the default gap in a narrower box (fewer grains)
  quick_particle_count: 800
  gravity_m_s2: 9.81
  gravity_tilt_friction: 0.45  # tau/p of the plain cell; dem/deck.py (single species: no segregation)
  gradient_accel_m_s2: 1.55  # rho_b a gap / p ~ 0.05; see lytag_binary.yaml
  seed: 10037
