"""ParaView output (continuum/io/field_export.py): the XDMF file beside a scene result, read back with
VTK's XDMF reader (vtkXdmfReader, the reader ParaView uses for XDMF files), must give the mesh
faces and, at every snapshot time, exactly the arrays stored in the HDF5 file.

Results come from real scene runs (flat binary 6.2 with transport, consistency 6.1 without), so a
change of the result layout in continuum/run.py shows up here."""

import os
from pathlib import Path
from xml.etree import ElementTree as ET

import h5py
import numpy as np
import pytest
from vtkmodules import vtkIOXdmf2 as vtk_xdmf
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline

from continuum.io.field_export import FieldExportError, write_xdmf
from continuum.run import run_scene

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def binary_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("binary") / "flat_binary_6_2.h5"
    run_scene(REPO / "cases/flat_binary_6_2.yaml", out)
    return out


@pytest.fixture(scope="module")
def single_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("single") / "consistency_6_1.h5"
    run_scene(REPO / "cases/consistency_6_1.yaml", out)
    return out


def read_vtk(xdmf_path):
    """Open an XDMF file with VTK; returns (reader, time steps or None)."""
    reader = vtk_xdmf.vtkXdmfReader()
    reader.SetFileName(str(xdmf_path))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    key = vtkStreamingDemandDrivenPipeline.TIME_STEPS()
    times = info.Get(key) if info.Has(key) else None
    return reader, times


def cell_arrays(grid):
    data = grid.GetCellData()
    return {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i))
            for i in range(data.GetNumberOfArrays())}


def check_mesh(grid, h5):
    r_faces, z_faces = h5["grid/r_faces"][()], h5["grid/z_faces"][()]
    assert grid.GetClassName() == "vtkRectilinearGrid"
    assert grid.GetDimensions() == (len(r_faces), len(z_faces), 1)
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetXCoordinates()), r_faces)
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetYCoordinates()), z_faces)


def check_static(arrays, h5):
    # VTK numbers cells with x (= r) fastest: the C-order ravel of the [z, r] arrays
    np.testing.assert_array_equal(arrays["volume"], h5["grid/volume"][()].ravel())
    np.testing.assert_array_equal(arrays["fill_fraction"], h5["grid/fill_fraction"][()].ravel())
    np.testing.assert_array_equal(arrays["critical_time"], h5["stagnant/critical_time"][()].ravel())


def test_snapshots_read_back_equal_hdf5(binary_result):
    xdmf = write_xdmf(binary_result)
    assert xdmf == binary_result.with_suffix(".xdmf")
    reader, times = read_vtk(xdmf)
    with h5py.File(binary_result, "r") as h5:
        species = [s.decode() for s in h5["outlet"].attrs["species"]]
        snaps = sorted(h5["snapshots"].values(), key=lambda g: g.attrs["time_s"])
        assert len(snaps) > 1
        np.testing.assert_array_equal(times, [g.attrs["time_s"] for g in snaps])
        for group in snaps:
            reader.UpdateTimeStep(float(group.attrs["time_s"]))
            grid = reader.GetOutputDataObject(0)
            check_mesh(grid, h5)
            arrays = cell_arrays(grid)
            cell_fields = [n for n in group if group[n].shape == h5["grid/volume"].shape]
            assert {"material_fraction", "flowing", "u_r", "u_z", "strain_rate"} <= set(cell_fields)
            assert set(arrays) == {*cell_fields, "velocity", "volume", "fill_fraction",
                                   "critical_time", *(f"composition_{name}" for name in species)}
            for name in cell_fields:
                np.testing.assert_array_equal(arrays[name], group[name][()].ravel(), err_msg=name)
            composition = group["composition"][()]
            for k, name in enumerate(species):
                np.testing.assert_array_equal(arrays[f"composition_{name}"], composition[k].ravel())
            u_r, u_z = group["u_r"][()].ravel(), group["u_z"][()].ravel()
            np.testing.assert_array_equal(arrays["velocity"],
                                          np.column_stack([u_r, u_z, np.zeros_like(u_r)]))
            check_static(arrays, h5)
        # the species differ at the last snapshot, so a swapped slab would not pass
        assert np.nanmax(np.abs(composition[0] - composition[1])) > 0.1


def test_xdmf_references_hdf5_without_copy(binary_result, tmp_path):
    xdmf = write_xdmf(binary_result, tmp_path / "views" / "scene.xdmf")
    assert not list(xdmf.parent.glob("*.partial"))
    root = ET.parse(xdmf).getroot()
    items = [item for item in root.iter("DataItem") if item.get("Format") == "HDF"]
    expected_ref = os.path.relpath(binary_result, xdmf.parent)
    with h5py.File(binary_result, "r") as h5:
        for item in items:
            ref, path = item.text.strip().split(":")
            assert ref == expected_ref
            assert path in h5 and item.get("Dimensions") == " ".join(map(str, h5[path].shape))
    # inline data is only the hyperslab selections (3 x 3 integers each)
    inline = [item for item in root.iter("DataItem") if item.get("Format") == "XML"]
    assert inline and all(item.get("Dimensions") == "3 3" for item in inline)
    # and VTK finds the HDF5 file from the other folder
    reader, times = read_vtk(xdmf)
    reader.UpdateTimeStep(times[-1])
    assert reader.GetOutputDataObject(0).GetNumberOfCells() > 0


def test_scene_without_transport_has_one_time_step_with_static_fields(single_result):
    """A single-size scene (no snapshots) is a temporal collection of one step at t = 0 s: a
    reader that asks for the time steps finds them (a bare uniform grid had none, and pyvista's
    XdmfReader failed on it)."""
    xdmf = write_xdmf(single_result)
    reader, times = read_vtk(xdmf)
    assert times is not None and tuple(times) == (0.0,)
    root = ET.parse(xdmf).getroot()
    collection = root.find("Domain/Grid")
    assert collection.get("CollectionType") == "Temporal" and len(collection.findall("Grid")) == 1
    reader.UpdateTimeStep(0.0)
    grid = reader.GetOutputDataObject(0)
    with h5py.File(single_result, "r") as h5:
        assert "snapshots" not in h5
        check_mesh(grid, h5)
        arrays = cell_arrays(grid)
        assert set(arrays) == {"volume", "fill_fraction", "critical_time"}
        check_static(arrays, h5)


def test_not_a_result_file_is_refused(tmp_path):
    bad = tmp_path / "other.h5"
    with h5py.File(bad, "w") as f:
        f["grid/r_faces"] = np.linspace(0.0, 1.0, 5)
    with pytest.raises(FieldExportError, match="/grid/z_faces"):
        write_xdmf(bad)
    assert not list(tmp_path.glob("*.xdmf*"))


def test_other_cell_fields_of_a_snapshot_are_exported_and_face_fields_left_out(binary_result,
                                                                              tmp_path):
    copy = tmp_path / "scene.h5"
    copy.write_bytes(binary_result.read_bytes())
    rng = np.random.default_rng(8)
    with h5py.File(copy, "a") as h5:
        group = min(h5["snapshots"].values(), key=lambda g: g.attrs["time_s"])
        n_z, n_r = h5["grid/volume"].shape
        pressure = rng.random((n_z, n_r))
        group.create_dataset("p", data=pressure).attrs["unit"] = "Pa"
        group.create_dataset("F_r_faces", data=rng.random((n_z, n_r + 1)))
        time_s = float(group.attrs["time_s"])
    reader, _ = read_vtk(write_xdmf(copy))
    reader.UpdateTimeStep(time_s)
    arrays = cell_arrays(reader.GetOutputDataObject(0))
    np.testing.assert_array_equal(arrays["p"], pressure.ravel())
    assert "F_r_faces" not in arrays
