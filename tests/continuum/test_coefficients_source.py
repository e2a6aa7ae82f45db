"""Coefficient modes of a scene: paper constants, the DEM coefficient file, refusal of unusable files."""

import json

import numpy as np
import pytest

from continuum.errors import CaseError
from continuum.io.case import load_case
from continuum.species.coefficients import scene_coefficients
from tests.conftest import scene_path


def coefficient_file(tmp_path, usable=True, fine_value=3e-8):
    entry = lambda v: {"value": v, "stderr": 0.1 * v if v is not None else None}
    species = {name: {"diffusion_m2_s": entry(v), "diffusion_scaled": entry(0.03),
                      "shear_segregation_m2_s": entry(2 * (v or 0)), "shear_segregation_scaled": entry(0.05),
                      "percolation_m2_s": entry(0.0), "percolation_scaled": entry(0.0)}
               for name, v in (("coarse", 5e-8), ("fine", fine_value))}
    path = tmp_path / "lytag_binary.json"
    path.write_text(json.dumps({"material": "lytag_binary", "usable": usable, "method": "green-kubo",
                                "trajectory_sha256": "abc", "species": species, "warnings": ["short"]}))
    return path


def test_paper_mode_uses_the_case_constants():
    co = scene_coefficients(load_case(scene_path("flat_binary_6_2")))
    assert np.allclose(co.diffusion, [4e-8, 1e-8]) and not co.scaled
    assert co.provenance["mode"] == "paper"


def test_file_mode_reads_values_by_species_name(tmp_path):
    case = load_case(scene_path("flat_binary_6_2"), {"physics.coefficients": "file"})
    co = scene_coefficients(case, coefficient_file(tmp_path))
    assert np.allclose(co.diffusion, [5e-8, 3e-8])
    assert np.allclose(co.shear_segregation, [1e-7, 6e-8])
    assert co.provenance["trajectory_sha256"] == "abc" and len(co.provenance["file_sha256"]) == 64


def test_scaled_mode_reads_dimensionless_values(tmp_path):
    case = load_case(scene_path("flat_binary_6_2"), {"physics.coefficients": "scaled",
                                                     "physics.diffusion_m2_s": None,
                                                     "physics.shear_segregation_m2_s": None,
                                                     "physics.percolation_m2_s": None})
    co = scene_coefficients(case, coefficient_file(tmp_path))
    assert co.scaled and np.allclose(co.diffusion, [0.03, 0.03])


def test_unusable_or_incomplete_files_are_refused(tmp_path):
    case = load_case(scene_path("flat_binary_6_2"), {"physics.coefficients": "file"})
    with pytest.raises(CaseError, match="unusable"):
        scene_coefficients(case, coefficient_file(tmp_path, usable=False))
    with pytest.raises(CaseError, match="no value for fine.diffusion_m2_s"):
        scene_coefficients(case, coefficient_file(tmp_path, fine_value=None))
    with pytest.raises(CaseError, match="does not exist"):
        scene_coefficients(case, tmp_path / "missing.json")


def test_file_measured_on_other_grains_is_refused(tmp_path):
    path = coefficient_file(tmp_path)
    data = json.loads(path.read_text())
    data["species"]["coarse"]["diameter_m"] = 0.0052      # the scene's coarse: accepted
    data["species"]["fine"]["diameter_m"] = 0.0026
    path.write_text(json.dumps(data))
    case = load_case(scene_path("flat_binary_6_2"), {"physics.coefficients": "file"})
    scene_coefficients(case, path)
    data["species"]["fine"]["diameter_m"] = 0.002         # another material's fines
    path.write_text(json.dumps(data))
    with pytest.raises(CaseError) as err:
        scene_coefficients(case, path)
    msg = str(err.value)
    assert "mixture.diameters_m" in msg and "fine = 0.0026" in msg and "0.002 m" in msg and "1%" in msg
