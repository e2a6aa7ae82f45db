# DEM stage: material file -> LIGGGHTS shear cells -> HDF5 trajectories.
#
#   results/dem/{material}/trajectory.h5                  plain shear cell (Green-Kubo statistics)
#   results/dem/{material}/trajectory_shear_gradient.h5   imposed shear-rate gradient (direct check of S)
#   results/dem/{material}/trajectory_gravity.h5          gravity across the gap (direct check of P)
#
# Each trajectory depends on its material file only (and the size in config["dem_size"], a param),
# so editing dem/materials/<m>.yaml reruns that material's cells and what depends on them.
# MPI ranks = the threads Snakemake grants the job (`--cores 1` runs LIGGGHTS serially). A quick
# cell (~1000 grains) asks for one thread: on 2 ranks it spends ~40 % of its time communicating
# (LIGGGHTS' timing breakdown) and ran 3-8 times slower than serially on a busy 2-core machine
# (results/benchmarks/dem.csv), so its three cells run serially, two at a time.

import sys

DEM_PYTHON = globals().get("PYTHON", sys.executable)
DEM_SIZE = config.get("dem_size", "default")
# cell kinds produced for every material; the coefficients stage reads this list
DEM_CELL_KINDS = ["shear", "shear_gradient", "gravity"]
DEM_THREADS = 1 if DEM_SIZE == "quick" else 2


def dem_trajectory_path(material, cell_kind):
    suffix = "" if cell_kind == "shear" else f"_{cell_kind}"
    return f"results/dem/{material}/trajectory{suffix}.h5"


DEM_TARGETS = [dem_trajectory_path(m, k) for m in config["materials"] for k in DEM_CELL_KINDS]


rule dem_shear_cell:
    """Plain Couette cell of one material."""
    input:
        material="dem/materials/{material}.yaml",
    output:
        "results/dem/{material}/trajectory.h5",
    log:
        driver="results/logs/dem/{material}.log",
        liggghts="results/logs/dem/{material}.liggghts.log",
    benchmark:
        "results/benchmarks/raw/dem_{material}.tsv"
    params:
        size=DEM_SIZE,
    wildcard_constraints:
        material=r"[A-Za-z0-9_\-]+",
    threads: DEM_THREADS
    shell:
        "{DEM_PYTHON} -m dem {input.material} {output} --size {params.size} --cell-kind shear"
        " --procs {threads} --liggghts-log {log.liggghts} > {log.driver} 2>&1"


rule dem_variant_cell:
    """Couette cell with an imposed shear-rate gradient or with gravity across the gap."""
    input:
        material="dem/materials/{material}.yaml",
    output:
        "results/dem/{material}/trajectory_{cell_kind}.h5",
    log:
        driver="results/logs/dem/{material}_{cell_kind}.log",
        liggghts="results/logs/dem/{material}_{cell_kind}.liggghts.log",
    benchmark:
        "results/benchmarks/raw/dem_{material}_{cell_kind}.tsv"
    params:
        size=DEM_SIZE,
    wildcard_constraints:
        material=r"[A-Za-z0-9_\-]+",
        cell_kind="shear_gradient|gravity",
    threads: DEM_THREADS
    shell:
        "{DEM_PYTHON} -m dem {input.material} {output} --size {params.size} --cell-kind {wildcards.cell_kind}"
        " --procs {threads} --liggghts-log {log.liggghts} > {log.driver} 2>&1"


rule dem_all:
    """Every DEM trajectory of the configured materials."""
    input:
        DEM_TARGETS,
