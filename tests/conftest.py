"""Shared test fixtures."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SCENES = ["consistency_6_1", "flat_binary_6_2", "conical_ternary_6_3"]


@pytest.fixture
def repo():
    return REPO


def scene_path(name):
    return REPO / "cases" / f"{name}.yaml"
