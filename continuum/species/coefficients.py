"""Segregation coefficients of a scene and where they came from.

Modes (case key physics.coefficients):
- paper:  the case's constants in m^2/s (physics.diffusion_m2_s, shear_segregation_m2_s,
          percolation_m2_s; a missing list means zeros);
- scaled: dimensionless values times the local gamma_dot d_k^2: the case's lists read as
          dimensionless when given, otherwise the '*_scaled' values of the material's
          coefficient file;
- file:   the m^2/s values of the material's coefficient file results/coefficients/<material>.json.
Species are matched by name. The values used and their provenance go into every result.
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from continuum.errors import CaseError

DIAMETER_TOLERANCE = 0.01    # relative: scene and DEM material must name the same grains
KEYS = {"diffusion": "diffusion_m2_s", "shear_segregation": "shear_segregation_m2_s",
        "percolation": "percolation_m2_s"}


@dataclass
class Coefficients:
    diffusion: np.ndarray           # (k,) m^2/s, or dimensionless when scaled
    shear_segregation: np.ndarray
    percolation: np.ndarray
    scaled: bool
    provenance: dict

    @property
    def all_zero(self):
        return not (np.any(self.diffusion) or np.any(self.shear_segregation) or np.any(self.percolation))


def coefficient_file_path(case):
    return Path("results/coefficients") / f"{case.params['material']}.json"


def _from_file(case, path, scaled):
    path = Path(path)
    if not path.exists():
        raise CaseError(f"{case.source}: physics.coefficients = {case.params['physics']['coefficients']!r} "
                        f"needs the coefficient file {path}, which does not exist (run the "
                        f"coefficients stage for material {case.params['material']!r})")
    text = path.read_text()
    data = json.loads(text)
    if data.get("usable") is False:
        raise CaseError(f"{case.source}: the coefficient file {path} is marked unusable "
                        f"({'; '.join(data.get('warnings', [])) or 'no plateau reached'}); rerun the "
                        f"DEM stage longer or choose physics.coefficients: paper")
    # a material swapped under a scene: coefficients measured on other grains do not apply
    for sp, d_case in zip(case.species, case.params["mixture"]["diameters_m"]):
        d_file = data["species"].get(sp, {}).get("diameter_m")
        if d_file is not None and abs(d_file - d_case) > DIAMETER_TOLERANCE * d_case:
            raise CaseError(f"{case.source}: mixture.diameters_m gives {sp} = {d_case!r} m but the "
                            f"coefficient file {path} was measured with {d_file!r} m; the scene's "
                            f"mixture must match material {case.params['material']!r} (within "
                            f"{DIAMETER_TOLERANCE:.0%})")
    values = {}
    for name, key in KEYS.items():
        field = f"{name}_scaled" if scaled else key
        row = []
        for sp in case.species:
            if sp not in data["species"]:
                raise CaseError(f"{case.source}: species {sp!r} is not in {path} "
                                f"(it has {sorted(data['species'])})")
            value = data["species"][sp].get(field, {}).get("value")
            if value is None:
                raise CaseError(f"{case.source}: {path} has no value for {sp}.{field} "
                                f"(plateau not reached?); it cannot be used")
            row.append(float(value))
        values[name] = np.array(row)
    provenance = {"mode": "scaled" if scaled else "file", "file": str(path),
                  "file_sha256": hashlib.sha256(text.encode()).hexdigest(),
                  "trajectory_sha256": data.get("trajectory_sha256", ""),
                  "method": data.get("method", "")}
    return values, provenance


def scene_coefficients(case, path=None):
    """Resolve the coefficients a scene uses (array per kind, species in case order)."""
    ph = case.params["physics"]
    mode = ph["coefficients"]
    n = len(case.species)
    case_values = {name: ph[key] for name, key in KEYS.items()}
    if mode == "paper" or (mode == "scaled" and any(v is not None for v in case_values.values())):
        values = {name: np.zeros(n) if v is None else np.asarray(v, float)
                  for name, v in case_values.items()}
        provenance = {"mode": mode, "source": f"case file {case.source}"}
    else:
        values, provenance = _from_file(case, path or coefficient_file_path(case), mode == "scaled")
    if not ph["segregation"] or n == 1:
        values = {name: np.zeros(n) for name in values}
        provenance = {**provenance, "note": "segregation off (single species or physics.segregation: false)"}
    units = "1 (times gamma_dot d^2)" if mode == "scaled" else "m2 s-1"
    provenance["units"] = units
    return Coefficients(values["diffusion"], values["shear_segregation"], values["percolation"],
                        mode == "scaled", provenance)
