"""Entry point of the coefficients stage: trajectory files in, a coefficient file and figures out.

    python -m coefficients.run MATERIAL TRAJECTORY.h5 OUT.json [--figures DIR]
           [--shear-gradient TRAJ.h5] [--gravity TRAJ.h5] [--blocks 8]

or `compute_coefficients(...)` from Python (the Snakemake rule calls this). The plain shear-cell
trajectory gives the Green-Kubo coefficients; the optional shear-gradient and gravity cells give
the direct cross-checks (absent cells are recorded as "available": false). A species whose
integral does not plateau is flagged in the file (usable = false, null values) and logged.
"""

import argparse
import logging

from coefficients import analysis, coefficient_file, figures
from dem.trajectory import read_trajectory

log = logging.getLogger("coefficients")


def planned_stages(species_names, gradient=False, gravity=False, with_cost=True, with_figures=False):
    """The stages `compute_coefficients` reports to its `progress` callback, in order."""
    plan = ["read shear cell"] + [f"Green-Kubo: {n}" for n in species_names]
    if gradient:
        plan += ["read shear-gradient cell", "direct shear segregation"]
    if gravity:
        plan += ["read gravity cell", "direct percolation"]
    if with_cost:
        plan.append("cost curve")
    plan.append("write coefficient file")
    if with_figures:
        plan += [f"figure {name}" for name in FIGURES]
    return plan


FIGURES = ("vacf", "msd", "cost", "cross_checks")


def compute_coefficients(material, trajectory_path, output_path, figure_dir=None,
                         gradient_path=None, gravity_path=None, n_blocks=analysis.N_BLOCKS,
                         with_cost=True, progress=None):
    """Compute, write (atomically) and return the coefficient document of one material.
    `progress(stage)`, if given, is called as each stage of `planned_stages` starts."""
    stage = progress or (lambda name: None)
    stage("read shear cell")
    traj = read_trajectory(trajectory_path)
    log.info("%s: %d particles, %d frames from %s", material, traj.n_particles, traj.n_frames,
             trajectory_path)
    result = analysis.analyse_shear_cell(traj, n_blocks,
                                         on_species=lambda name: stage(f"Green-Kubo: {name}"))
    checks = {"green_kubo_vs_einstein": coefficient_file.einstein_check(result)}
    hashes = {}
    direct_s = gradient = gravity = None
    if gradient_path:
        stage("read shear-gradient cell")
        gradient = read_trajectory(gradient_path)
        stage("direct shear segregation")
        direct_s = analysis.direct_shear_segregation(gradient, n_blocks)
        hashes["shear_gradient"] = coefficient_file.sha256_of(gradient_path)
    checks["shear_segregation"] = coefficient_file.direct_check(
        analysis.gk_differences(result, "shear_segregation"), direct_s, "shear_gradient")
    direct_p = None
    if gravity_path:
        shear_diff = None
        if direct_s is not None and direct_s["log_shear_gradient_1_m"]:
            shear_diff = {n: (s["difference_m2_s"]["value"], s["difference_m2_s"]["stderr"])
                          for n, s in direct_s["species"].items()}
        stage("read gravity cell")
        gravity = read_trajectory(gravity_path)
        stage("direct percolation")
        direct_p = analysis.direct_percolation(gravity, shear_diff, n_blocks)
        hashes["gravity"] = coefficient_file.sha256_of(gravity_path)
    checks["percolation"] = coefficient_file.direct_check(
        analysis.gk_differences(result, "percolation"), direct_p, "gravity")
    if with_cost:
        stage("cost curve")
    cost = analysis.cost_curve(traj, n_blocks=n_blocks) if with_cost else []
    cells = [traj.parameters] + [t.parameters for t in (gradient, gravity) if t is not None]
    doc = coefficient_file.build_document(
        material, str(traj.parameters.get("material_sha256", "")),
        coefficient_file.sha256_of(trajectory_path), traj.parameters, result, checks, cost, hashes,
        dem_size=coefficient_file.dem_size_of(cells))
    for w in doc["warnings"]:
        log.warning(w)
    stage("write coefficient file")
    coefficient_file.write_atomic(output_path, doc)
    if figure_dir:
        plots = {"vacf": (figures.plot_vacf, result), "msd": (figures.plot_msd, result),
                 "cost": (figures.plot_cost, cost),
                 "cross_checks": (figures.plot_cross_checks, checks)}
        for name in FIGURES:
            stage(f"figure {name}")
            plot, data = plots[name]
            plot(data, f"{figure_dir}/{name}.png")
    return doc


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("material")
    p.add_argument("trajectory")
    p.add_argument("output")
    p.add_argument("--figures")
    p.add_argument("--shear-gradient")
    p.add_argument("--gravity")
    p.add_argument("--blocks", type=int, default=analysis.N_BLOCKS)
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    compute_coefficients(a.material, a.trajectory, a.output, a.figures, a.shear_gradient,
                         a.gravity, a.blocks)


if __name__ == "__main__":
    main()
