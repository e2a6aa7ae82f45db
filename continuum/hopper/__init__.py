"""The hopper: wall profile R(z) and fill surface (`geometry`), the axisymmetric cut-cell grid with
exact volumes and face areas (`grid`), and the initial composition of the fill (`fill`)."""
