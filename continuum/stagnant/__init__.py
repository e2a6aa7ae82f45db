"""Nedderman's stagnant-zone model as extended by the paper (eqs 3-5): the critical time T_c(r, z)
at which each point starts to flow, the crater of the free surface and the end of discharge
(`model`); the flowing fraction of a cell, the share of it past T_c (`flowing_fraction`); the stress
of the fill at rest, Janssen in the cylinder and a slice balance in the cone (`stress_at_rest`)."""
