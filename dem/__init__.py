"""DEM stage: LIGGGHTS shear cells from material files, trajectories to HDF5 (SI units).

Public API (what the coefficients stage and the Snakemake rules call):

    from dem import run_cell, load_material
    summary = run_cell(material_path, out_path, size="default", cell_kind="shear", n_procs=1,
                       log_path=None)

* ``material_path``: a material file, dem/materials/<name>.yaml (schema: dem.material_file).
* ``out_path``: the HDF5 trajectory to write (layout: dem.trajectory; read it with
  ``dem.trajectory.read_trajectory``).
* ``size``: "default" (Green-Kubo statistics; minutes) or "quick" (tests; seconds).
* ``cell_kind``: "shear" (plain Couette cell, no body force), "shear_gradient" (the same cell with
  a uniform acceleration along +x, which makes the shear rate vary across the gap), "gravity"
  (gravity along -z, across the gap). See dem.deck for the physics of each.
* ``n_procs``: MPI ranks (1 = serial).
* returns a dict of the main measurements (fitted shear rate, solid fraction, wall stress, ...).
* raises ``MaterialError`` (bad material file, before any work), ``LiggghtsError`` (LIGGGHTS'
  own ERROR lines) or ``RunCheckError`` (a failed physical check); then no trajectory exists.

Command line: ``python -m dem MATERIAL.yaml OUT.h5 [--size quick] [--cell-kind shear] [--procs N]``.

Modules: material_file (schema, loader), cell (geometry, counts, packing, time step), deck
(schedule, template rendering), liggghts (running the binary), dump (raw output readers),
analysis (measurements and checks), driver (run_cell), trajectory (the file format).
"""

from dem.analysis import RunCheckError
from dem.driver import run_cell
from dem.liggghts import LiggghtsError
from dem.material_file import MaterialError, load_material

__all__ = ["run_cell", "load_material", "MaterialError", "LiggghtsError", "RunCheckError"]
