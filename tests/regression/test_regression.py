"""The outlet curves and the synthetic coefficients match the stored fixtures
(tests/regression/fixtures.py says what they are and how to regenerate them).

Tolerance: 1e-9 of each curve's largest value. The same code on two machines differs in the
13th-14th digit (round-off in a different order: fused multiply-adds, library versions); a change
of the physics or of the discretisation moves the curves by 1e-4 and more."""

import json

import numpy as np
import pytest

from tests.regression.fixtures import DATA, OUTLET_SCENES, VERSION, outlet_masses, synthetic_coefficients

RTOL = 1e-9


@pytest.fixture(scope="module")
def stored_outlet():
    return json.loads((DATA / f"outlet_{VERSION}.json").read_text())["scenes"]


@pytest.fixture(scope="module")
def computed_outlet(tmp_path_factory):
    return outlet_masses(tmp_path_factory.mktemp("regression"))


@pytest.mark.parametrize("scene", list(OUTLET_SCENES))
def test_outlet_curve_is_the_stored_one(scene, stored_outlet, computed_outlet):
    stored, computed = np.asarray(stored_outlet[scene]), computed_outlet[scene]
    assert computed.shape == stored.shape
    scale = np.abs(stored).max(axis=0)
    worst = np.max(np.abs(computed - stored) / scale)
    assert worst <= RTOL, f"{scene}: outlet mass moved by {worst:.3g} of its largest value"


def test_synthetic_coefficients_are_the_stored_ones(tmp_path):
    stored = json.loads((DATA / f"coefficients_{VERSION}.json").read_text())["values"]
    computed = synthetic_coefficients(tmp_path)
    for name, values in stored.items():
        for k, (a, b) in enumerate(zip(computed[name], values)):
            if b is None:
                assert a is None, f"{name}[{k}]: {a} where the fixture has none"
            else:
                assert a == pytest.approx(b, rel=RTOL, abs=1e-18), f"{name}[{k}]"
