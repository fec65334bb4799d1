"""Particle packings for ice blocks (pure numpy, no YADE import).

A block of size Lx x Lz (2D, monolayer in the x-z plane) or Lx x Ly x Lz (3D) is
filled with spheres of diameter ``a``:

* 2D: triangular lattice, rows along x spaced a*sqrt(3)/2 in z, odd rows shifted
  by a/2.  Each particle stands for a cell of area a^2*sqrt(3)/2 and (per unit
  out-of-plane thickness a) volume a^3*sqrt(3)/2.
* 3D: hexagonal close packing, close-packed (triangular) layers in x-y stacked
  ABAB along z with spacing a*sqrt(2/3).  Cell volume a^3/sqrt(2).

"Amorphous" packings add a seeded uniform jitter of +-jitter*a to every
coordinate (in-plane only in 2D).  Bonds join every pair whose spheres
(radius ``contact_radius``) touch initially -- for the regular lattice these are
exactly the 6 (2D) or 12 (3D) nearest neighbours.

The *effective* block dimensions (what the particles stand for) are returned so
that stresses and strains are computed on the represented volume.
"""
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

SQRT3_2 = np.sqrt(3.0) / 2.0
SQRT2_3 = np.sqrt(2.0 / 3.0)


@dataclass
class Packing:
    pos: np.ndarray          # (N,3) particle centres [m]
    a: float                 # nominal particle diameter (lattice spacing) [m]
    dim: int                 # 2 or 3
    cell_volume: float       # volume each particle stands for [m^3]
    size: tuple              # effective block size (Lx, Ly, Lz) [m] (Ly = a in 2D)
    bonds: np.ndarray        # (M,2) index pairs i<j of initially bonded neighbours
    rest_length: np.ndarray  # (M,) initial centre distances [m]
    jitter: float            # jitter amplitude as a fraction of a

    @property
    def n(self):
        return len(self.pos)

    @property
    def packing_fraction(self):
        """Sphere volume / cell volume (0.6046 in 2D, 0.7405 in 3D)."""
        return (np.pi / 6.0) * self.a ** 3 / self.cell_volume


def lattice_counts(size, a, dim):
    """Numbers of particles along each axis that fit in the requested block."""
    Lx, Ly, Lz = size
    if dim == 2:
        nx = int(np.floor(Lx / a + 1e-9))
        nz = int(np.floor(Lz / (a * SQRT3_2) + 1e-9))
        return nx, 1, nz
    nx = int(np.floor(Lx / a + 1e-9))
    ny = int(np.floor(Ly / (a * SQRT3_2) + 1e-9))
    nz = int(np.floor(Lz / (a * SQRT2_3) + 1e-9))
    return nx, ny, nz


def build_packing(size, a, dim=2, jitter=0.0, seed=0, origin=(0.0, 0.0, 0.0)):
    """Fill a block with particles.

    size   -- requested (Lx, Ly, Lz) [m]; Ly ignored in 2D.
    origin -- lower corner of the block [m]; the lowest particle centres sit at
              origin + a/2 so the block's bottom face is at origin[2].
    """
    nx, ny, nz = lattice_counts(size, a, dim)
    if min(nx, ny, nz) < 1:
        raise ValueError("block smaller than one particle")
    ox, oy, oz = origin
    r = a / 2.0
    if dim == 2:
        i, k = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
        i, k = i.ravel(), k.ravel()
        x = ox + r + a * i + (k % 2) * r
        z = oz + r + a * SQRT3_2 * k
        pos = np.column_stack([x, np.zeros_like(x) + oy, z])
        cell = a ** 3 * SQRT3_2
        eff = (nx * a, a, nz * a * SQRT3_2)
    else:
        i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
        i, j, k = i.ravel(), j.ravel(), k.ravel()
        x = ox + r + a * i + (j % 2) * r + (k % 2) * r
        y = oy + r + a * SQRT3_2 * j + (k % 2) * a / (2.0 * np.sqrt(3.0))
        z = oz + r + a * SQRT2_3 * k
        pos = np.column_stack([x, y, z])
        cell = a ** 3 / np.sqrt(2.0)
        eff = (nx * a, ny * a * SQRT3_2, nz * a * SQRT2_3)
    if jitter > 0:
        rng = np.random.default_rng(seed)
        d = rng.uniform(-jitter * a, jitter * a, size=pos.shape)
        if dim == 2:
            d[:, 1] = 0.0
        pos = pos + d
    # YADE bonds every pair that touches at the first step: the same pairs here
    tree = cKDTree(pos)
    pairs = np.array(sorted(tree.query_pairs(2.0 * contact_radius(a, jitter))),
                     dtype=np.int64).reshape(-1, 2)
    rest = np.linalg.norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], axis=1) if len(pairs) else np.zeros(0)
    return Packing(pos=pos, a=a, dim=dim, cell_volume=cell, size=eff, bonds=pairs,
                   rest_length=rest, jitter=jitter)


def contact_radius(a, jitter):
    """Radius given to every sphere so that all bonded neighbours touch or overlap.

    For the regular lattice this is a/2 plus a 1e-6 relative margin (so that the
    collider sees exactly-touching neighbours despite round-off); with jitter the
    closest approach of neighbours can be a*(1-2*jitter*sqrt(dim)) and the farthest
    a*(1+2*jitter*sqrt(dim)), so the radius covers the farthest.  Bonds are put at
    rest at their initial distance (YADE's ``unp`` offset), so the overlap carries
    no force.
    """
    return 0.5 * a * (1.0 + 2.0 * jitter * np.sqrt(3.0)) * (1.0 + 1e-6)


def subset(packing, keep):
    """The packing with only the particles where ``keep`` is True (order kept), their
    bonds renumbered; cell volume, effective size and jitter are unchanged."""
    keep = np.asarray(keep, bool)
    if keep.shape != (packing.n,):
        raise ValueError("keep must hold one flag per particle")
    new = np.full(packing.n, -1, dtype=np.int64)
    new[keep] = np.arange(int(keep.sum()))
    b = packing.bonds
    both = keep[b[:, 0]] & keep[b[:, 1]] if len(b) else np.zeros(0, bool)
    return Packing(pos=packing.pos[keep], a=packing.a, dim=packing.dim, cell_volume=packing.cell_volume,
                   size=packing.size, bonds=new[b[both]].reshape(-1, 2), rest_length=packing.rest_length[both],
                   jitter=packing.jitter)
