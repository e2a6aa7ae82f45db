"""Species transport and segregation (paper eq 1): bounded TVD advection on the grid
(`advection`), the species step of the kinematic closure (`transport`), the segregation fluxes and
the strain rate that drives them (`segregation`), and the coefficients of a scene with their
provenance (`coefficients`)."""
