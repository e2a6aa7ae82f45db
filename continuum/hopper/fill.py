"""Initial composition of the fill, cell by cell.

- uniform: the mixture's weight fractions everywhere.
- compartments: a segregation-tester profile (paper section 5): N compartments of equal radial
  width from the axis to the wall, the most elevated compartment at the axis; cell (j, i) takes
  the compartment of its relative radius r_c / R(z_c) (centroid), so in a cone the pattern
  narrows with the wall, as central filling lays it down.
- table: weight fractions at radii r_n (m, measured in the cylinder), interpolated linearly in
  the relative radius r_c / R(z_c) * R_cyl and held constant beyond the ends.
All species share one solid density, so weight fractions equal solid-volume compositions c_k.
"""

import numpy as np


def initial_composition(case, grid):
    """Composition c (n_species, n_z, n_r) of the fill; rows sum to one in every cell."""
    fill = case.params["fill"]
    n_k = len(case.species)
    relative = grid.r_centroid / np.maximum(case.hopper.wall_radius(grid.z_centroid), 1e-300)
    relative = np.clip(relative, 0.0, 1.0)
    if fill["composition"] == "uniform":
        c = np.broadcast_to(case.weight_fractions[:, None, None], (n_k,) + grid.shape).copy()
    elif fill["composition"] == "compartments":
        rows = np.asarray(fill["compartment_weight_fractions"])          # (N, n_k)
        # the cumulative share of the cross-section inside r is (r/R) for equal radial widths
        # and (r/R)^2 for equal areas
        share = relative**2 if fill["compartment_widths"] == "equal_area" else relative
        index = np.minimum((share * len(rows)).astype(int), len(rows) - 1)
        c = np.moveaxis(rows[index], -1, 0)
    else:
        radii = np.asarray(fill["table_radius_m"])
        rows = np.asarray(fill["table_weight_fractions"])
        r = relative * case.hopper.cylinder_radius
        c = np.stack([np.interp(r, radii, rows[:, k]) for k in range(n_k)])
    return c / c.sum(axis=0, keepdims=True)
