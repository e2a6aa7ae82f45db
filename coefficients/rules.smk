# Coefficients stage: DEM trajectories -> results/coefficients/{material}.json + figures.
#
# Inputs (written by dem/rules.smk):
#   results/dem/{material}/trajectory.h5                  plain shear cell (Green-Kubo)
#   results/dem/{material}/trajectory_shear_gradient.h5   direct check of S (optional)
#   results/dem/{material}/trajectory_gravity.h5          direct check of P (optional)
# The variant cells are inputs only when the DEM rules (included before this file) have a rule
# whose output matches them, or list them in DEM_CELL_KINDS; `--config coefficients_cross_checks=false`
# switches them off. Without them the coefficient file records the cross-checks as
# "available": false.


def _dem_rules_make(kind):
    probe = f"results/dem/{(config['materials'] or ['any'])[0]}/trajectory_{kind}.h5"
    return kind in globals().get("DEM_CELL_KINDS", ()) or any(
        out.match(probe) is not None for r in workflow.rules for out in r.output)


COEFFICIENT_CHECK_CELLS = [
    kind for kind in ("shear_gradient", "gravity")
    if str(config.get("coefficients_cross_checks", True)).lower() not in ("false", "0", "no")
    and _dem_rules_make(kind)
]

COEFFICIENT_FIGURES = ["vacf.png", "msd.png", "cost.png", "cross_checks.png"]

COEFFICIENT_TARGETS = expand("results/coefficients/{material}.json",
                             material=config["materials"])


def coefficient_inputs(wildcards):
    inputs = {"shear": f"results/dem/{wildcards.material}/trajectory.h5"}
    for kind in COEFFICIENT_CHECK_CELLS:
        inputs[kind] = f"results/dem/{wildcards.material}/trajectory_{kind}.h5"
    return inputs


rule coefficients:
    """Green-Kubo D, S, P per species with block errors, cutoffs and cross-checks."""
    input:
        unpack(coefficient_inputs),
    output:
        json="results/coefficients/{material}.json",
        figures=[report(f"results/figures/coefficients/{{material}}/{name}",
                        caption=f"../report/coefficients/{name.removesuffix('.png')}.rst",
                        category="{material}", subcategory="coefficients") for name in COEFFICIENT_FIGURES],
    log:
        "results/logs/coefficients/{material}.log",
    benchmark:
        "results/benchmarks/raw/coefficients_{material}.tsv"
    wildcard_constraints:
        material=r"[A-Za-z0-9_\-]+",
    threads: 1
    script:
        "scripts/coefficients_rule.py"


rule coefficients_all:
    """All materials' coefficient files."""
    input:
        COEFFICIENT_TARGETS,
