# Core-flow segregation pipeline. Thin by design: configuration, one rules file per stage,
# and the targets. See README.md for the picture and ../design notes.
#
#   snakemake --cores 2 all          everything, end to end (DEM -> coefficients -> continuum -> figures)
#   snakemake --cores 2 continuum    continuum stage and its figures only
#   snakemake --cores 1 all --configfile config/quick.yaml   the whole chain in about a minute
#                                    (quick DEM cells, one material; run it in a scratch clone)

import sys

configfile: "config/config.yaml"

report: "report/workflow.rst"

# the interpreter running this workflow (the project venv) runs every stage
PYTHON = sys.executable

include: "dem/rules.smk"
include: "coefficients/rules.smk"
include: "continuum/rules.smk"


rule all:
    input:
        DEM_TARGETS,
        COEFFICIENT_TARGETS,
        CONTINUUM_TARGETS,
