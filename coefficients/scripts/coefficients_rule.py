"""Snakemake script of rule `coefficients`: reads snakemake.input, calls the library, logs its
stages as they start (the job's progress in results/logs/coefficients/<material>.log)."""

import logging
import os

from coefficients.run import compute_coefficients

snakemake = globals()["snakemake"]  # injected by Snakemake

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO, filemode="w",
                    format="%(asctime)s %(levelname)s %(name)s: %(message)s")
log = logging.getLogger("coefficients")
inputs = snakemake.input
compute_coefficients(
    material=snakemake.wildcards.material,
    trajectory_path=inputs.shear,
    output_path=snakemake.output.json,
    figure_dir=os.path.dirname(snakemake.output.figures[0]),
    gradient_path=inputs.get("shear_gradient"),
    gravity_path=inputs.get("gravity"),
    progress=lambda stage: log.info("stage: %s", stage),
)
