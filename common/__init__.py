"""Plumbing shared by the three stages (dem, coefficients, continuum): YAML 1.2 numbers, field
validation of input files, atomic result files, the code version, progress on stderr, and the
numba decorator whose cache is keyed to the code."""
