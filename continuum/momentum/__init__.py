"""The bulk-momentum flow closure (paper eqs 2, 2a, 2b): the pseudo-viscosity (`viscosity`), the
implicit solver of the momentum and continuity equations (`solver`, its assembly `kernels` and
per-step `step_kernels`, the null-space solve `nullspace`), the transport of the solids and species
by its fluxes (`transport`, bounded faces `faces`), the surface avalanche (`avalanche`), the
scene-level loop (`closure`), and the single-fraction discharge with its flow diagnostics
(`discharge`)."""
