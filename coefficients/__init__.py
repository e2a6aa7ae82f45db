"""Coefficients stage: DEM trajectories -> Green-Kubo transport coefficients per species (SI units).

    from coefficients.run import compute_coefficients
    doc = compute_coefficients("lytag_binary", "results/dem/lytag_binary/trajectory.h5",
                               "results/coefficients/lytag_binary.json",
                               figure_dir="results/figures/coefficients/lytag_binary",
                               gradient_path=..., gravity_path=...)   # optional cross-check cells

Command line: ``python -m coefficients.run MATERIAL TRAJ.h5 OUT.json [--figures DIR]
[--shear-gradient TRAJ.h5] [--gravity TRAJ.h5]``.

Modules, from the bottom up:
  correlation       FFT cross-/auto-correlations and MSD, vectorised over particles
  greenkubo         running integral, first-plateau cutoff rule, block standard errors
  profile           core band (wall bands excluded), mean profile U(z), fitted shear rate, v'
  block_statistics  per-species, per-block correlation functions of the drift-free motion
  estimators        definitions of D (tensor), S, P and their scaled forms; Einstein check
  drift             direct non-equilibrium drift relative to the mixture (S, P cross-checks)
  analysis          orchestration over cells; error against DEM cost
  coefficient_file  the JSON layout the continuum stage reads; atomic writer
  figures           VACF/running integral, MSD, cost, cross-check figures
  synthetic         Ornstein-Uhlenbeck cells with known coefficients (tests, benchmarks)
  run               entry point (Snakemake rule and command line)
"""
