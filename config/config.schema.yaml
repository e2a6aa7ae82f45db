# JSON schema (draft 2020-12, in YAML) of the workflow's configuration: config/config.yaml, a
# --configfile given after it (config/quick.yaml) and --config KEY=VALUE overrides. The Snakefile
# validates the merged configuration with snakemake.utils.validate when the workflow is parsed,
# so a bad value stops the run before any job starts, naming the key. Names must also exist as
# files (cases/<scene>.yaml, dem/materials/<material>.yaml): the Snakefile checks that after this
# schema, which cannot see files. A new configuration key must be added here (unknown keys are
# refused, so that a misspelt one, e.g. dem-size, is not silently ignored).
$schema: "https://json-schema.org/draft/2020-12/schema"
description: configuration of the core-flow segregation workflow (Snakefile)
type: object
additionalProperties: false
required: [scenes, materials]
properties:
  scenes:
    description: scene names, each a file cases/<scene>.yaml run by the continuum stage
    type: array
    uniqueItems: true
    items:
      type: string
      pattern: "^[A-Za-z0-9_\\-]+$"
  materials:
    description: DEM material names, each a file dem/materials/<material>.yaml run by the DEM and coefficients stages
    type: array
    uniqueItems: true
    items:
      type: string
      pattern: "^[A-Za-z0-9_\\-]+$"
  dem_size:
    description: size of the DEM cells; "default" (converged coefficients, minutes per material) or "quick" (tests of the machinery, seconds)
    type: string
    enum: [default, quick]
    default: default
  coefficients_cross_checks:
    description: run the shear-gradient and gravity DEM cells for the direct checks of S and P (false, 0 or no switch them off)
    type: [boolean, integer, string]
    default: true
