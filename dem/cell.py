"""Shear-cell geometry and initial configuration (SI units: m, kg, s).

Plane Couette cell: periodic in x and y, walls normal to z, flow along x. Flat primitive walls slip
and do not shear the bed (measured with this LIGGGHTS build), and so does a single touching square
layer of the smallest grains: a bed of coarse grains slides over its shallow bumps, the shear band
locks to one wall and the other slips (measured: lytag_binary, quick cell). A rough layer of the
largest grains on a square lattice of spacing 1.5 d_max (the previous design) is no better for a
mixture: its hollows are d_min wide, fines fill them in a regular pattern, and two ordered layers
of pure fines grow on that template next to each wall and take up much of the wall speed
(measured, lytag_binary default cell at 40 1/s: those layers sheared at ~90 1/s, the core at
31 1/s, 71 % of 2U/h). Each wall is therefore two layers of glued spheres moved as one rigid body:

* a rough layer facing the bed, a random monolayer of the material's own grains (random
  sequential addition of discs of the species' diameters, largest first, each species covering
  its volume fraction of the area as a plane section through the mixed bed would, the finest
  filling the rest; each sphere's bottom at a random height within ROUGH_DEPTH_DIAMETERS d_max
  above the sealing layer's top plane): a disordered, bumpy surface of the bed's own sizes.
  Coplanar spheres are not enough: with every rough sphere resting on one plane the fines still
  grew two ordered layers on it (measured: the core again at 75 % of 2U/h);
* behind it a sealing layer of the smallest grains (d_min), touching, on a square lattice: its holes
  are 0.41 d_min wide, so no mobile grain can leave the cell.

Wall atoms all carry the mass of one d_max grain of the material (the sealing spheres are made
denser), so that the equal force per atom that keeps the top wall rigid (fix aveforce) gives equal
accelerations. The wall's reference height (the "wall band centre" of the trajectory) is the
plane through the centres of d_max spheres whose bottoms sit mid-depth in the rough layer. The box side L is a multiple of d_min (the sealing lattice). The top wall's rough layer is
the bottom one's mirror image.

Counts. Weight fractions w_i become number fractions x_i = (w_i / d_i^3) / sum_j (w_j / d_j^3)
(equal solid density), rounded to exact integers that sum to the requested count by the largest-
remainder rule; LIGGGHTS reads exactly these particles from a data file, so the counts per species
are exact (no insertion by mass flow rate).

Size of the box. L^2 = V_solid / (phi_guess * gap), phi_guess = 0.6, so that the compacted bed fills
the target gap; L is at least 3 d_max so that the largest grains do not interact with their own
periodic images across one grain. The actual gap is set by the confining pressure.

Initial packing: random sequential addition (largest first, overlap tests through a cell list) at
solid fraction 0.3 between the walls,
seeded (a prime above 10000), so the same material file gives the same start. Compaction from 0.3 to
~0.6 is done by the pressure-controlled top wall in LIGGGHTS.

Time step: a fraction 0.2 of the Rayleigh time of the smallest grain,
T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)) (stable with this build;
Hertz contact times are several T_R at these speeds).
"""

from dataclasses import dataclass

import numpy as np

PHI_GUESS = 0.6          # compacted solid fraction used to size the box
PHI_LOOSE = 0.3          # solid fraction of the initial random packing
RAYLEIGH_FRACTION = 0.2  # time step / Rayleigh time
MIN_SIDE_DIAMETERS = 3.0
ROUGH_FAILURES = 3000          # consecutive failed placements that end the random rough layer
ROUGH_COVERAGE = 0.6           # target projected area fraction of the coarser species' share
ROUGH_DEPTH_DIAMETERS = 0.5    # rough spheres' bottoms spread over this many d_max above the seal


def rayleigh_time(diameter, density, youngs_modulus, poisson):
    """Rayleigh wave time across a sphere of `diameter` (m) -> s."""
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson))
    return np.pi * 0.5 * diameter * np.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def species_counts(diameters, weight_fractions, total):
    """Exact particle count per species from weight fractions (largest-remainder rounding)."""
    d = np.asarray(diameters, dtype=float)
    w = np.asarray(weight_fractions, dtype=float)
    x = (w / d**3) / np.sum(w / d**3)
    raw = x * total
    counts = np.floor(raw).astype(int)
    order = np.argsort(-(raw - counts), kind="stable")
    counts[order[: total - counts.sum()]] += 1
    return counts


@dataclass
class Cell:
    """Everything about the cell LIGGGHTS needs, in SI units."""

    side: float                 # L, box length in x and y, m
    z_hi: float                 # top of the (fixed) box, m; bottom at z = 0
    seal_diameter: float        # d_min, sealing layer, m
    rough_diameter: float       # d_max, rough layer, m
    n_seal: int                 # sealing spheres per side of the lattice
    rough_xy: np.ndarray        # (n_rough, 2) x, y of the rough-layer spheres (both walls), m
    rough_d: np.ndarray         # (n_rough,) their diameters, m
    rough_offset: np.ndarray    # (n_rough,) reference plane minus sphere centre (bottom wall), m
    seal_offset: float          # reference plane minus sealing-layer centre plane, m
    z_bottom_wall: float        # centres of the bottom rough layer, m
    z_top_wall: float           # initial centres of the top rough layer, m
    counts: np.ndarray          # (n_species,) mobile particles per species
    positions: np.ndarray       # (n, 3) initial mobile positions, m
    species: np.ndarray         # (n,) species index of each mobile particle (ids 1..n in order)
    diameters: np.ndarray       # (n,) m
    timestep: float             # s

    @property
    def wall_area(self):
        return self.side * self.side

    @property
    def n_rough(self):
        """Spheres in one wall's rough layer."""
        return len(self.rough_d)

    @property
    def n_wall_atoms(self):
        """Atoms in one wall (both layers)."""
        return self.n_seal**2 + self.n_rough

    def rough_z_offsets(self):
        """Height of each rough sphere's centre below the wall's reference plane, m (negative:
        above it). Mirrored for the top wall."""
        return self.rough_offset

    @property
    def xcm_offset(self):
        """Reference plane minus the wall's centre of mass along z (bottom wall; mirrored for the
        top), m: every wall atom has the same mass."""
        return (self.seal_offset * self.n_seal**2 + self.rough_z_offsets().sum()) / self.n_wall_atoms

    @property
    def mobile_clearance(self):
        """Reference plane to the highest point of the rough layer (bottom wall), m: the loose
        packing starts above it."""
        return float(np.max(0.5 * self.rough_d - self.rough_offset))

    @property
    def wall_diameter(self):
        """Diameter of the spheres facing the bed (the rough layer), m."""
        return self.rough_diameter


def _random_packing(diam, side, z_lo, z_hi, rng, max_tries=20000):
    """Random sequential addition of spheres (given order) in [0,side)^2 x [z_lo, z_hi], periodic x, y.

    A cell list of cells at least d_max wide (the largest contact distance) limits the overlap test
    of a candidate to the grains in its own and the neighbouring cells."""
    pos = np.empty((len(diam), 3))
    n_xy = max(1, int(side // diam.max()))
    h_xy = side / n_xy
    h_z = diam.max()
    cells = {}

    def key(p):
        return int(p[0] // h_xy) % n_xy, int(p[1] // h_xy) % n_xy, int((p[2] - z_lo) // h_z)

    for k, d in enumerate(diam):
        r = 0.5 * d
        for _ in range(max_tries):
            p = np.array([rng.uniform(0, side), rng.uniform(0, side), rng.uniform(z_lo + r, z_hi - r)])
            cx, cy, cz = key(p)
            near = {((cx + i) % n_xy, (cy + j) % n_xy, cz + l) for i in (-1, 0, 1) for j in (-1, 0, 1) for l in (-1, 0, 1)}
            idx = [q for c in near for q in cells.get(c, ())]
            if idx:
                delta = pos[idx] - p
                delta[:, :2] -= side * np.round(delta[:, :2] / side)     # minimum image in x, y
                if np.any(np.einsum("ij,ij->i", delta, delta) < (0.5 * (diam[idx] + d)) ** 2):
                    continue
            pos[k] = p
            cells.setdefault((cx, cy, cz), []).append(k)
            break
        else:
            raise RuntimeError(f"random packing: no room for particle {k} (d = {d} m) after {max_tries} tries")
    return pos


def _random_rough_layer(d_species, volume_fractions, side, depth, rng, max_failures=ROUGH_FAILURES):
    """Random sequential addition of non-overlapping spheres in a slab above a plane (periodic
    square of `side`), the bottom of each sphere at a uniform random height in [0, depth] above
    the plane; largest species first, species i added until its spheres' cross-sections cover
    volume_fractions[i] * ROUGH_COVERAGE of the area (a plane section through a random mixture
    shows each species' volume fraction as its area fraction, Delesse's principle), the smallest
    species then filling the rest until `max_failures` consecutive placements fail.
    Returns (xy (n, 2), bottom heights (n,), d (n,)), m."""
    xyz, dd = np.empty((0, 3)), np.empty(0)
    order = np.argsort(-np.asarray(d_species))
    area = side * side
    for rank, i in enumerate(order):
        d = float(d_species[i])
        target = np.inf if rank == len(order) - 1 else volume_fractions[i] * ROUGH_COVERAGE * area
        covered, failures = 0.0, 0
        while covered < target and failures < max_failures:
            p = np.array([*rng.uniform(0.0, side, 2), rng.uniform(0.0, depth) + 0.5 * d])
            delta = xyz - p
            delta[:, :2] -= side * np.round(delta[:, :2] / side)
            if np.any(np.einsum("ij,ij->i", delta, delta) < (0.5 * (dd + d)) ** 2):
                failures += 1
                continue
            xyz, dd = np.vstack([xyz, p]), np.append(dd, d)
            covered += 0.25 * np.pi * d * d
            failures = 0
    return xyz[:, :2], xyz[:, 2] - 0.5 * dd, dd


def build_cell(material, particle_count, gap, seed):
    """Box, walls, exact species counts and a seeded loose initial packing for `material`."""
    species = material["species"]
    d_species = np.array([s["diameter_m"] for s in species])
    counts = species_counts(d_species, [s["weight_fraction"] for s in species], particle_count)
    # mobile ids 1..n are grouped by species in the file's order; the packing inserts the largest
    # first so the big grains find room, positions are random (seeded)
    species_of = np.repeat(np.arange(len(species)), counts)
    diameters = d_species[species_of]
    d_s, d_r = float(d_species.min()), float(d_species.max())
    v_solid = float(np.sum(np.pi / 6.0 * diameters**3))
    side = max(np.sqrt(v_solid / (PHI_GUESS * gap)), MIN_SIDE_DIAMETERS * d_r)
    n_seal = int(np.ceil(side / d_s))
    side = n_seal * d_s
    height_loose = v_solid / (PHI_LOOSE * side * side)
    depth = ROUGH_DEPTH_DIAMETERS * d_r
    # reference plane: centres of d_max spheres whose bottoms sit mid-depth above the seal's top
    z_bottom = d_s + 0.5 * depth + 0.5 * d_r
    rng = np.random.default_rng(seed)
    volume = counts * d_species**3
    rough_xy, rough_bottom, rough_d = _random_rough_layer(d_species, volume / volume.sum(), side, depth, rng)
    rough_offset = z_bottom - (d_s + rough_bottom + 0.5 * rough_d)
    seal_offset = z_bottom - 0.5 * d_s
    clearance = float(np.max(0.5 * rough_d - rough_offset))     # reference plane to the layer's top
    z_lo_mobile = z_bottom + clearance
    z_hi_mobile = z_lo_mobile + height_loose
    z_top = z_hi_mobile + clearance
    order = np.argsort(-diameters, kind="stable")
    positions = np.empty((len(diameters), 3))
    positions[order] = _random_packing(diameters[order], side, z_lo_mobile, z_hi_mobile, rng)
    rho = material["solid_density_kg_m3"]
    dt = RAYLEIGH_FRACTION * rayleigh_time(d_s, rho, material["youngs_modulus_Pa"], material["poisson_ratio"])
    return Cell(side=side, z_hi=z_top + seal_offset + 0.5 * d_s, seal_diameter=d_s, rough_diameter=d_r,
                n_seal=n_seal, rough_xy=rough_xy, rough_d=rough_d, rough_offset=rough_offset,
                seal_offset=seal_offset, z_bottom_wall=z_bottom, z_top_wall=z_top, counts=counts,
                positions=positions, species=species_of, diameters=diameters, timestep=float(dt))


def _lattice(n, side):
    grid = (np.arange(n) + 0.5) * (side / n)
    gx, gy = np.meshgrid(grid, grid, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()])


def write_data_file(path, cell, density):
    """LIGGGHTS data file (atom_style granular: id type diameter density x y z).

    Types: 1..n_species mobile grains, n_species+1 bottom wall, n_species+2 top wall (both layers).
    Mobile ids first, 1..n. Wall atoms all have the mass of a d_max grain of `density` (kg m-3)."""
    n_species = len(cell.counts)
    mass = density * np.pi / 6.0 * cell.rough_diameter**3
    n_mobile = len(cell.diameters)
    lines = []
    for i in range(n_mobile):
        x, y, z = cell.positions[i]
        lines.append(f"{i + 1} {cell.species[i] + 1} {cell.diameters[i]:.9e} {density:.6e} {x:.9e} {y:.9e} {z:.9e}")
    next_id = n_mobile + 1
    d_s = cell.seal_diameter
    seal_gap = cell.seal_offset                 # reference plane to sealing-layer centre
    seal_xy = _lattice(cell.n_seal, cell.side)
    dz = cell.rough_z_offsets()
    seal = np.full(len(seal_xy), d_s)
    layers = ((n_species + 1, seal_xy, cell.z_bottom_wall - seal_gap + 0 * seal, seal),
              (n_species + 1, cell.rough_xy, cell.z_bottom_wall - dz, cell.rough_d),
              (n_species + 2, cell.rough_xy, cell.z_top_wall + dz, cell.rough_d),
              (n_species + 2, seal_xy, cell.z_top_wall + seal_gap + 0 * seal, seal))
    for wall_type, xy, zs, ds in layers:
        for (x, y), z, d in zip(xy, zs, ds):
            rho = mass / (np.pi / 6.0 * d**3)
            lines.append(f"{next_id} {wall_type} {d:.9e} {rho:.6e} {x:.9e} {y:.9e} {z:.9e}")
            next_id += 1
    header = (f"LIGGGHTS data file: shear cell (SI units)\n\n{next_id - 1} atoms\n{n_species + 2} atom types\n\n"
              f"0 {cell.side:.9e} xlo xhi\n0 {cell.side:.9e} ylo yhi\n0 {cell.z_hi:.9e} zlo zhi\n\nAtoms\n\n")
    with open(path, "w") as f:
        f.write(header + "\n".join(lines) + "\n")
