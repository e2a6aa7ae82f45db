"""The crater volume table in numpy (`geometry.crater_remaining`, issue 22) against the numba loop
it replaced, kept here as the reference: the same numbers, not close ones (the terms are summed in
the loop's order)."""

import numpy as np
import pytest

from common.jit import njit
from continuum.hopper.geometry import (
    FillSurface,
    Hopper,
    crater_remaining,
    fill_profile,
    remaining_volumes,
)
from continuum.io.case import load_case
from continuum.stagnant.model import CRATER_INTERVALS
from tests.conftest import scene_path


@njit
def loop_crater_remaining(edges, c0, c1, apex, tan_phi):
    """geometry._crater_remaining before issue 22: per apex, per interval, per piece, per node."""
    g = 1.0 / np.sqrt(3.0)
    out = np.empty(apex.size)
    cuts = np.empty(4)
    for k in range(apex.size):
        a = apex[k]
        total = 0.0
        for j in range(edges.size - 1):
            lo, hi = edges[j], edges[j + 1]
            n = 0
            cuts[n] = lo
            n += 1
            meet = np.inf
            if 1.0 / tan_phi != c1[j]:
                meet = (c0[j] + a / tan_phi) / (1.0 / tan_phi - c1[j])
            first, second = min(a, meet), max(a, meet)
            if lo < first < hi:
                cuts[n] = first
                n += 1
            if lo < second < hi and second != first:
                cuts[n] = second
                n += 1
            cuts[n] = hi
            n += 1
            for s in range(n - 1):
                mid, half = 0.5 * (cuts[s] + cuts[s + 1]), 0.5 * (cuts[s + 1] - cuts[s])
                for x in (-g, g):
                    z = mid + half * x
                    o = max(c0[j] + c1[j] * z, 0.0)
                    inner = min(max((z - a) / tan_phi, 0.0), o)
                    total += half * np.pi * max(o * o - inner * inner, 0.0)
        out[k] = total
    return out


def table_inputs(hopper, surface, n_intervals):
    """remaining_volumes' arguments to the kernel: edges and the outer radius's lines."""
    profile = fill_profile(hopper, surface, surface.apex_height)
    edges = np.union1d(np.linspace(0.0, surface.apex_height, n_intervals + 1), profile.edges)
    pieces = profile.on(edges)
    slope = (pieces.hi - pieces.lo) / np.diff(edges)
    return edges, pieces.lo - slope * edges[:-1], slope


@pytest.mark.parametrize("scene", ["consistency_6_1", "flat_binary_6_2", "conical_ternary_6_3"])
def test_paper_scene_tables_equal_the_loop(scene):
    """The stagnant-zone model's table (1200 apexes from the fill's top to below the lowest
    crater, StagnantZoneModel.build) and the end-of-discharge apex, on each paper scene."""
    case = load_case(scene_path(scene))
    tan_phi = np.tan(case.repose_angle)
    apex = np.append(np.linspace(case.surface.apex_height,
                                 -case.hopper.cylinder_radius * tan_phi - 1e-9, 1200),
                     -case.hopper.outlet_radius * tan_phi)
    edges, c0, c1 = table_inputs(case.hopper, case.surface, CRATER_INTERVALS)
    got = crater_remaining(edges, c0, c1, apex, float(tan_phi))
    np.testing.assert_array_equal(got, loop_crater_remaining(edges, c0, c1, apex, float(tan_phi)))
    assert got[0] > 0.99 * got.max() and got[-2] == 0.0    # full under the top, empty below


@pytest.mark.parametrize("heap", [0.0, np.radians(32.0)])
@pytest.mark.parametrize("n_intervals", [1, 7, 777])
def test_cone_with_ledge_equals_the_loop(heap, n_intervals):
    """A cone with a ledge (R_b > r_out), rims inside and above the cone, apexes above the fill,
    through it and below the hopper, at coarse and fine partitions."""
    hopper = Hopper(0.3, 0.6, 0.4, 0.03, 0.08)
    phi = np.radians(28.0)
    for rim in (0.25, 0.75):
        surface = FillSurface(rim, heap, float(hopper.wall_radius(rim)))
        apex = np.linspace(surface.apex_height + 0.05, -0.3 * np.tan(phi) - 0.05, 301)
        edges, c0, c1 = table_inputs(hopper, surface, n_intervals)
        got = crater_remaining(edges, c0, c1, apex, float(np.tan(phi)))
        np.testing.assert_array_equal(
            got, loop_crater_remaining(edges, c0, c1, apex, float(np.tan(phi))))
        np.testing.assert_array_equal(remaining_volumes(hopper, surface, apex, phi, n_intervals),
                                      got)
        assert np.all(np.diff(got) <= 1e-15 * got.max()) and got[0] > 0.0 and got[-1] == 0.0


def test_no_apex_gives_no_volume():
    edges, c0, c1 = table_inputs(Hopper(0.3, 0.6, 0.4, 0.03, 0.03),
                                 FillSurface(0.8, 0.0, 0.3), 4)
    assert crater_remaining(edges, c0, c1, np.zeros(0), 0.5).shape == (0,)
