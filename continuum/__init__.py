"""Continuum stage: the axisymmetric core-flow discharge of a hopper, species by species.

One subpackage per part of the model; imports run one way, from the top of this list down:

    run.py       one scene end to end (validate, build, solve, write);  __main__.py  the command line
    kinematic/   the kinematic flow closure (Nedderman's channel flux field, its time-loop kernel)
    momentum/    the bulk-momentum flow closure (pseudo-viscosity, solver, null-space solve,
                 transport of the solids and species, surface avalanche, closure loop)
    species/     species transport and segregation (advection, the species step, segregation
                 fluxes, the coefficients of a scene)
    stagnant/    Nedderman's stagnant-zone model (critical time, crater), the flowing fraction of a
                 cell, the stress at rest
    hopper/      geometry (wall, fill surface, volumes), the cut-cell grid, the initial fill
    io/          at the edges: scene files and their schema, result files, the outlet record and
                 table, field export, figures
    result.py    what a closure returns;  errors.py  the errors a scene or a run can raise

Where each equation of the paper lives: docs/model.md.
"""
