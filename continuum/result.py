"""What a flow closure returns (the kinematic and the momentum closure alike): the outlet record,
the species volumes at the start and the end, snapshots of the fields, and the solver's statistics.
"""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class DischargeResult:
    times: np.ndarray            # (n_steps,) s, end of each step
    outlet_volume: np.ndarray    # (n_steps, k) m^3 of bulk material of each species out per step
    initial: np.ndarray          # (k, n_z, n_r) m^3 per species at t = 0
    final: np.ndarray            # (k, n_z, n_r) m^3 per species at the end
    snapshots: dict              # time -> dict of fields
    stats: dict = field(default_factory=dict)


def snapshot(m, M, flowing, F_r, F_z, gamma, grid):
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(M > 0.0, m / np.where(M > 0.0, M, 1.0), np.nan)
        ur_f = np.where(grid.area_r > 0, F_r / np.where(grid.area_r > 0, grid.area_r, 1.0), 0.0)
        uz_f = np.where(grid.area_z > 0, F_z / np.where(grid.area_z > 0, grid.area_z, 1.0), 0.0)
        uz_f[0] = np.where(grid.outlet_area > 0, F_z[0] / np.where(grid.outlet_area > 0, grid.outlet_area, 1.0), 0.0)
        material_fraction = np.where(grid.volume > 0.0, M / np.where(grid.volume > 0, grid.volume, 1.0), 0.0)
    return {"composition": c, "material_fraction": material_fraction, "flowing": flowing.copy(),
            "u_r": 0.5 * (ur_f[:, 1:] + ur_f[:, :-1]), "u_z": 0.5 * (uz_f[1:] + uz_f[:-1]),
            "strain_rate": gamma.copy()}
