"""From physical ice parameters to YADE's micro parameters (pure numpy, no YADE).

YADE's ``CohFrictMat`` between two equal spheres of radius R gives
``kn = E_y R``, ``ks = poisson_y kn``, ``kr = alphaKr ks R^2``, ``ktw = alphaKtw ks R^2``,
normal adhesion ``normalCohesion R^2`` and shear adhesion ``shearCohesion R^2``
(measured on YADE 2023.02a).  This module chooses E_y,
poisson_y, the cohesions and the sphere density so that the *assembly* has

* Young's modulus E (calibrated: E = C(dim, r) kn / a, see stiffness.py and
  data/calibration.json),
* bond fracture at tensile bond strain eps_c (breaking force kn eps_c a),
* bulk density rho over the volume each particle stands for (not the sphere's
  own volume), so a block's mass and buoyancy are those of solid ice.
"""
import dataclasses
import functools
import math
from dataclasses import dataclass, asdict

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from . import calibration, lattice, stiffness
from .ice import porosity_mask


def modulus_factor(dim, shear_ratio, alpha_kr):
    """C in E = C kn / a, and the lattice's Poisson ratio(s).

    2D: closed form (exact for the triangular lattice).  3D: the value stored in
    data/calibration.json for this (shear_ratio, alpha_kr), measured by a static
    linear solve of an HCP block (``make calibrate``); other combinations are
    solved on the fly on a 10x10x10 block (about 1 s).
    """
    if dim == 2:
        C, nu = stiffness.modulus_factor_2d(shear_ratio)
        return C, {"nu_xz": nu}
    entry = calibration.hcp_entry(shear_ratio, alpha_kr)
    if entry is not None:
        return entry["C"], {"nu_xz": entry["nu_xz"], "nu_xy": entry["nu_xy"]}
    return measure_modulus_factor_3d(shear_ratio, alpha_kr, size=10)


def measure_modulus_factor_3d(shear_ratio, alpha_kr, size=10):
    p = lattice.build_packing((size, size, size), 1.0, 3)
    kn, R = 1.0, 0.5
    ks = shear_ratio * kn
    res = stiffness.static_tension(p, kn, ks, alpha_kr * ks * R * R, alpha_kr * ks * R * R, R)
    # a sparse direct solve: its last bits depend on the CPU's BLAS kernels, so keep 9 digits
    # (the finite-size error is 1e-2) and every CPU builds the same micro stiffness
    sig = lambda x: float(f"{x:.9g}")  # noqa: E731
    return sig(res["E"] / kn), {"nu_xz": sig(res["nu_xz"]), "nu_xy": sig(res["nu_xy"])}


def _unit_stiffness(a, shear_ratio, alpha_kr):
    """kn = 1 and the ks, kr and contact radius that go with it (the lattice's ratios are scale-free)."""
    R = lattice.contact_radius(a, 0.0)
    ks = shear_ratio
    return 1.0, ks, alpha_kr * ks * R * R, R


@functools.lru_cache(maxsize=None)
def _intact_modulus(size, a, dim, shear_ratio, alpha_kr):
    """The static modulus of the intact regular block (the same for every seed: the seed only jitters)."""
    kn, ks, kr, R = _unit_stiffness(a, shear_ratio, alpha_kr)
    return stiffness.static_tension(lattice.build_packing(size, a, dim), kn, ks, kr, kr, R)["E"]


def measure_porosity_modulus(size, a, dim, porosity, seed, shear_ratio, alpha_kr):
    """Young's modulus and Poisson ratio (nu_xz) of a block whose bonds a ``porosity`` breaks at start, drawn as
    the scenes draw them (ice.porosity_mask, sorted bonds, the run's seed), by a static linear solve
    (stiffness.static_tension): (E / E of the same block intact, nu).  Unit stiffnesses (the ratio is scale-free)."""
    pk = lattice.build_packing(size, a, dim, seed=seed)
    kn, ks, kr, R = _unit_stiffness(a, shear_ratio, alpha_kr)
    intact = _intact_modulus(tuple(size), a, dim, shear_ratio, alpha_kr)
    order = np.array(sorted(map(tuple, pk.bonds.tolist())), dtype=np.int64)
    bonds = order[~porosity_mask(len(order), porosity, seed)]
    # the load-bearing block is its largest bonded piece: a boundary particle whose few bonds all broke is loose
    # (it would make the stiffness matrix singular), and carries nothing
    _, comp = connected_components(sp.coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])),
                                                 shape=(pk.n, pk.n)), directed=False)
    keep = comp == np.bincount(comp).argmax()
    rest = np.linalg.norm(pk.pos[bonds[:, 1]] - pk.pos[bonds[:, 0]], axis=1)
    pk = lattice.subset(dataclasses.replace(pk, bonds=bonds, rest_length=rest), keep)
    r = stiffness.static_tension(pk, kn, ks, kr, kr, R)
    return r["E"] / intact, r["nu_xz"]


@dataclass
class MicroParams:
    radius: float           # contact radius of every sphere [m]
    kn: float               # bond normal stiffness [N/m]
    ks: float               # bond shear stiffness [N/m]
    kr: float               # bending stiffness [N m/rad]
    ktw: float              # twist stiffness [N m/rad]
    young: float            # CohFrictMat.young [Pa] (micro, not the assembly's E)
    poisson: float          # CohFrictMat.poisson = ks/kn [-]
    normal_cohesion: float  # CohFrictMat.normalCohesion [Pa]
    shear_cohesion: float   # CohFrictMat.shearCohesion [Pa]
    density: float          # CohFrictMat.density [kg/m^3] (sphere density)
    mass: float             # particle mass [kg]
    inertia: float          # particle moment of inertia [kg m^2]
    break_force: float      # normal force at which a bond breaks [N]
    modulus_factor: float   # C in E = C kn / a
    lattice_poisson: dict   # Poisson ratio(s) of the lattice (predicted)

    def asdict(self):
        return asdict(self)


def micro_params(E, rho, a, eps_c, dim, shear_ratio, alpha_kr, shear_strength_ratio, jitter=0.0):
    C, nus = modulus_factor(dim, shear_ratio, alpha_kr)
    R = lattice.contact_radius(a, jitter)
    kn = E * a / C
    ks = shear_ratio * kn
    kr = alpha_kr * ks * R * R
    cell = a ** 3 * (math.sqrt(3.0) / 2.0 if dim == 2 else 1.0 / math.sqrt(2.0))
    mass = rho * cell
    density = mass / (4.0 / 3.0 * math.pi * R ** 3)
    fb = kn * eps_c * a
    ncoh = fb / R ** 2
    return MicroParams(radius=R, kn=kn, ks=ks, kr=kr, ktw=kr, young=kn / R, poisson=shear_ratio,
                       normal_cohesion=ncoh, shear_cohesion=shear_strength_ratio * ncoh,
                       density=density, mass=mass, inertia=0.4 * mass * R * R, break_force=fb,
                       modulus_factor=C, lattice_poisson=nus)


def local_damping_from_contact_damping(c_contact, kn, mass):
    """Cundall local damping coefficient with the same collision restitution as a
    viscous contact dashpot c_contact [N s/m] (the paper's C' = 1e5 N s/m).

    A dashpot on a contact of stiffness kn between two particles of mass m
    (reduced mass m/2) has damping ratio zeta = c/(2 sqrt(kn m/2)) and restitution
    e = exp(-pi zeta / sqrt(1 - zeta^2)).  YADE's local damping D scales the
    unbalanced force by (1 - D sgn(F.v)), which gives e^2 = (1-D)/(1+D) for one
    collision, so D = (1 - e^2)/(1 + e^2).
    """
    if c_contact <= 0:
        return 0.0
    zeta = c_contact / (2.0 * math.sqrt(kn * mass / 2.0))
    if zeta >= 1.0:
        return 1.0 - 1e-9
    e = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
    return (1.0 - e * e) / (1.0 + e * e)


def floor_young(kn_floor, E_y, R):
    """CohFrictMat.young of a floor box that gives contact stiffness kn_floor with a
    sphere of micro modulus E_y, radius R (YADE: kn = 2 E1 R E2 R / (E1 R + E2 R))."""
    k_ice = E_y * R
    if kn_floor >= 2.0 * k_ice:
        raise ValueError("floor stiffness must be below twice the particle stiffness")
    return kn_floor * E_y / (2.0 * E_y * R - kn_floor)


def floor_poisson(ks_floor, E_floor, E_y, poisson_y, R):
    """CohFrictMat.poisson of a floor box giving contact shear stiffness ks_floor
    (YADE: ks = 2 (E1 nu1 R)(E2 nu2 R) / (E1 nu1 R + E2 nu2 R))."""
    k1 = E_y * poisson_y * R
    if ks_floor >= 2.0 * k1:
        raise ValueError("floor shear stiffness must be below twice the particle shear stiffness")
    k2 = ks_floor * k1 / (2.0 * k1 - ks_floor)
    return k2 / (E_floor * R)
