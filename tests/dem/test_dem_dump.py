"""The text-dump reader against a hand-written two-frame dump, and its refusals."""

import numpy as np
import pytest

from dem.dump_reader import DumpError, read_dump

FRAME = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS pp pp ff
0 0.02
0 0.02
0 0.05
ITEM: ATOMS id type diameter xu yu zu vx vy vz
1 1 5.2e-3 0.001 0.002 {z1} 0.1 0.0 -0.01
2 2 2.6e-3 -0.003 0.004 0.020 -0.2 0.05 0.0
"""


def test_two_frames(tmp_path):
    path = tmp_path / "t.dump"
    path.write_text(FRAME.format(step=100, z1=0.010) + FRAME.format(step=106, z1=0.011))
    d = read_dump(path)
    assert d["steps"].tolist() == [100, 106]
    assert d["types"].tolist() == [1, 2] and d["diameter"].tolist() == [5.2e-3, 2.6e-3]
    assert d["position"].shape == (2, 2, 3)
    assert d["position"][1, 0].tolist() == [0.001, 0.002, 0.011]
    assert np.allclose(d["velocity"][0, 1], [-0.2, 0.05, 0.0])


def test_truncated_dump_is_refused(tmp_path):
    path = tmp_path / "t.dump"
    text = FRAME.format(step=100, z1=0.010) + FRAME.format(step=106, z1=0.011)
    path.write_text(text[: text.rfind("2 2 2.6e-3")])
    with pytest.raises(DumpError, match="truncated"):
        read_dump(path)


def test_changing_ids_are_refused(tmp_path):
    path = tmp_path / "t.dump"
    path.write_text(FRAME.format(step=100, z1=0.010) + FRAME.format(step=106, z1=0.011).replace("\n2 2 ", "\n3 2 "))
    with pytest.raises(DumpError, match="ids"):
        read_dump(path)
