"""ParaView output of a scene: an XDMF file beside its HDF5 result.

    write_xdmf("results/continuum/flat_binary_6_2/flat_binary_6_2.h5")
    # -> results/continuum/flat_binary_6_2/flat_binary_6_2.xdmf; open it in ParaView

XDMF is a small XML description ("light data") of meshes and fields whose arrays stay in the HDF5
file ("heavy data"); ParaView and VisIt open it directly. Nothing is copied: every array in the
XDMF file is a reference `<scene>.h5:/group/dataset`, written relative to the XDMF file, so the two
files move together.

What is described (the result file is written by `continuum.io.results.write_result`):

- the mesh: the meridional (r, z) plane of the axisymmetric grid as an XDMF `2DRectMesh`, nodes at
  the faces `/grid/r_faces` (x = r, m) and `/grid/z_faces` (y = z, m), so ParaView builds a
  vtkRectilinearGrid of n_z x n_r cells; every field is cell-centred, indexed [z, r] like the grid.
  Cells outside the hopper wall have `volume` 0 (the cut-cell open volume);
- a temporal collection, one step per snapshot group `/snapshots/NNN` at its `time_s`, with one
  cell attribute per field: `material_fraction`, `flowing`, `u_r`, `u_z`, `strain_rate` and any
  other (n_z, n_r) dataset of the group (the momentum closure's `p`, `mu`, ...), the vector
  `velocity` = (u_r, u_z, 0) for glyphs and stream lines, and the composition split per species,
  `composition_<species>` (a hyperslab of `composition` (k, n_z, n_r); names from the `/outlet`
  attribute `species`);
- in every step, the static fields `volume` (/grid/volume, m^3), `fill_fraction` and the
  stagnant-zone critical time `critical_time` (/stagnant/critical_time, s; NaN in empty cells).

A single-size scene on the kinematic closure has no snapshots (no species transport runs): its
XDMF file is then a temporal collection of one step, at t = 0 s, with the static fields only
(the critical time says when each cell starts to flow). It is a collection all the same, so that
every result reads alike: a reader that asks for the time steps (pyvista's XdmfReader, ParaView's
animation bar) finds them; a bare uniform grid gave none. Each attribute carries its unit (the
dataset's `unit` attribute) as an XDMF `Information` element.

The file is written under a temporary name and renamed when complete, like every result file.
"""

import os
from pathlib import Path
from xml.etree import ElementTree as ET

import h5py
import numpy as np

from common.atomic import write_bytes

SNAPSHOT_FIELDS = ("material_fraction", "flowing", "u_r", "u_z", "strain_rate")
STATIC_FIELDS = (("volume", "/grid/volume"), ("fill_fraction", "/grid/fill_fraction"),
                 ("critical_time", "/stagnant/critical_time"))

# numpy dtype kind and size -> XDMF NumberType and Precision
_NUMBER_TYPES = {("f", 8): ("Float", "8"), ("f", 4): ("Float", "4"),
                 ("i", 1): ("Char", "1"), ("u", 1): ("UChar", "1"),
                 ("i", 4): ("Int", "4"), ("i", 8): ("Int", "8"),
                 ("u", 4): ("UInt", "4")}


class FieldExportError(ValueError):
    """A result file that lacks what the XDMF description needs."""


def _dims(shape):
    return " ".join(str(int(n)) for n in shape)


def _hdf_item(parent, h5file, ref, dataset):
    """A DataItem pointing at one HDF5 dataset (no copy)."""
    key = (dataset.dtype.kind, dataset.dtype.itemsize)
    if key not in _NUMBER_TYPES:
        raise FieldExportError(f"{dataset.name}: dtype {dataset.dtype} has no XDMF number type")
    number_type, precision = _NUMBER_TYPES[key]
    item = ET.SubElement(parent, "DataItem", Dimensions=_dims(dataset.shape),
                         NumberType=number_type, Precision=precision, Format="HDF")
    item.text = f"{ref}:{dataset.name}"
    return item


def _attribute(grid, name, unit, attribute_type="Scalar"):
    attr = ET.SubElement(grid, "Attribute", Name=name, AttributeType=attribute_type,
                         Center="Cell")
    if unit:
        ET.SubElement(attr, "Information", Name="unit", Value=str(unit))
    return attr


def _cell_field(grid, h5file, ref, name, dataset):
    _hdf_item(_attribute(grid, name, dataset.attrs.get("unit")), h5file, ref, dataset)


def _species_field(grid, h5file, ref, name, dataset, k):
    """Species k of a (k, n_z, n_r) dataset, as an XDMF hyperslab (start, stride, count rows).
    The slab's own Dimensions must be the 2-D cell shape: with (1, n_z, n_r) the XDMF 2 reader of
    VTK/ParaView fails ("Can't Write Temp Dataset")."""
    _, n_z, n_r = dataset.shape
    slab = ET.SubElement(_attribute(grid, name, dataset.attrs.get("unit")), "DataItem",
                         ItemType="HyperSlab", Dimensions=_dims((n_z, n_r)),
                         Type="HyperSlab")
    selection = ET.SubElement(slab, "DataItem", Dimensions="3 3", NumberType="Int",
                              Format="XML")
    selection.text = f"{k} 0 0 1 1 1 1 {n_z} {n_r}"
    _hdf_item(slab, h5file, ref, dataset)


def _velocity_field(grid, h5file, ref, u_r, u_z):
    """(u_r, u_z, 0) as a 3-component cell vector, joined by the reader from the two datasets."""
    n_z, n_r = u_r.shape
    join = ET.SubElement(_attribute(grid, "velocity", u_r.attrs.get("unit"), "Vector"),
                         "DataItem", ItemType="Function", Function="JOIN($0, $1, 0 * $0)",
                         Dimensions=_dims((n_z, n_r, 3)))
    _hdf_item(join, h5file, ref, u_r)
    _hdf_item(join, h5file, ref, u_z)


def _mesh(grid, h5file, ref):
    r_faces, z_faces = h5file["/grid/r_faces"], h5file["/grid/z_faces"]
    ET.SubElement(grid, "Topology", TopologyType="2DRectMesh",
                  Dimensions=_dims((z_faces.shape[0], r_faces.shape[0])))
    geometry = ET.SubElement(grid, "Geometry", GeometryType="VXVY")
    _hdf_item(geometry, h5file, ref, r_faces)
    _hdf_item(geometry, h5file, ref, z_faces)


def _static_fields(grid, h5file, ref, cell_shape):
    for name, path in STATIC_FIELDS:
        if path in h5file and h5file[path].shape == cell_shape:
            _cell_field(grid, h5file, ref, name, h5file[path])


def _species_names(h5file, n_species):
    raw = h5file["/outlet"].attrs.get("species") if "/outlet" in h5file else None
    names = [s.decode() if isinstance(s, bytes) else str(s) for s in np.atleast_1d(raw)] \
        if raw is not None else []
    if len(names) != n_species:
        names = [f"species{k}" for k in range(n_species)]
    return names


def _snapshot_groups(h5file):
    """Snapshot groups sorted by time: [(time_s, group)]."""
    if "snapshots" not in h5file:
        return []
    groups = [h5file["snapshots"][key] for key in sorted(h5file["snapshots"])]
    return sorted(((float(g.attrs["time_s"]), g) for g in groups), key=lambda tg: tg[0])


def _snapshot_fields(grid, h5file, ref, group, species, cell_shape):
    """Every cell field of a snapshot group: the known ones first, then any other (n_z, n_r)
    dataset (e.g. the momentum closure's pressure), and each (k, n_z, n_r) dataset split per
    species. Datasets of other shapes (face values) are left out."""
    names = [n for n in SNAPSHOT_FIELDS if n in group]
    names += sorted(n for n in group if n not in SNAPSHOT_FIELDS and n != "composition")
    for name in names:
        dataset = group[name]
        if not isinstance(dataset, h5py.Dataset):
            continue
        if dataset.shape == cell_shape:
            _cell_field(grid, h5file, ref, name, dataset)
        elif name in SNAPSHOT_FIELDS:
            raise FieldExportError(f"{dataset.name}: shape {dataset.shape}, expected "
                                   f"{cell_shape} (n_z, n_r)")
        elif dataset.shape == (len(species), *cell_shape):
            for k, species_name in enumerate(species):
                _species_field(grid, h5file, ref, f"{name}_{species_name}", dataset, k)
    if "u_r" in group and "u_z" in group:
        _velocity_field(grid, h5file, ref, group["u_r"], group["u_z"])
    if "composition" in group:
        composition = group["composition"]
        if composition.shape[1:] != cell_shape or composition.shape[0] != len(species):
            raise FieldExportError(f"{composition.name}: shape {composition.shape}, expected "
                                   f"({len(species)}, {cell_shape[0]}, {cell_shape[1]})")
        for k, name in enumerate(species):
            _species_field(grid, h5file, ref, f"composition_{name}", composition, k)


def xdmf_tree(h5file, ref):
    """The XDMF document (an ElementTree root) for an open result file; `ref` is the HDF5 file
    name as the XDMF file should refer to it."""
    for path in ("/grid/r_faces", "/grid/z_faces", "/grid/volume"):
        if path not in h5file:
            raise FieldExportError(f"{h5file.filename}: no {path}; not a continuum result file")
    cell_shape = h5file["/grid/volume"].shape
    expected = (h5file["/grid/z_faces"].shape[0] - 1, h5file["/grid/r_faces"].shape[0] - 1)
    if cell_shape != expected:
        raise FieldExportError(f"/grid/volume: shape {cell_shape}, expected {expected} from the faces")
    scene = str(h5file.attrs.get("scene", Path(h5file.filename).stem))

    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    collection = ET.SubElement(domain, "Grid", Name=scene, GridType="Collection",
                               CollectionType="Temporal")
    snapshots = _snapshot_groups(h5file)
    if not snapshots:              # no transport: one step at t = 0 with the static fields
        grid = ET.SubElement(collection, "Grid", Name=f"{scene}_static", GridType="Uniform")
        ET.SubElement(grid, "Time", Value="0.0")
        _mesh(grid, h5file, ref)
        _static_fields(grid, h5file, ref, cell_shape)
        return root

    species = _species_names(h5file, snapshots[0][1]["composition"].shape[0]) \
        if "composition" in snapshots[0][1] else []
    for time_s, group in snapshots:
        grid = ET.SubElement(collection, "Grid", Name=f"{scene}_{group.name.rsplit('/', 1)[-1]}",
                             GridType="Uniform")
        ET.SubElement(grid, "Time", Value=repr(time_s))
        _mesh(grid, h5file, ref)
        _snapshot_fields(grid, h5file, ref, group, species, cell_shape)
        _static_fields(grid, h5file, ref, cell_shape)
    return root


def write_xdmf(h5_path, xdmf_path=None):
    """Write the XDMF description of a scene result `h5_path` (default: same name, `.xdmf`).

    Returns the path written. Raises FieldExportError if the file is not a continuum result.
    """
    h5_path = Path(h5_path)
    xdmf_path = Path(xdmf_path) if xdmf_path is not None else h5_path.with_suffix(".xdmf")
    xdmf_path.parent.mkdir(parents=True, exist_ok=True)
    ref = os.path.relpath(h5_path.resolve(), xdmf_path.resolve().parent)
    with h5py.File(h5_path, "r") as h5file:
        root = xdmf_tree(h5file, ref)
    ET.indent(root)
    write_bytes(xdmf_path, b'<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n'
                + ET.tostring(root, encoding="utf-8") + b"\n")
    return xdmf_path
