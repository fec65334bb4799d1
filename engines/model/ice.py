"""The ice model's maths that needs no YADE: gravity, floor springs, the stable time
step of a bonded block, Weibull bond strengths and the cryostatic prestress
(paper Sect. 2; engines/yade/block.py puts them into YADE).
"""
import math

import numpy as np

from . import stiffness
from .water import submerged_fraction

RIGID_FLOOR_FACTOR = 1000.0    # floor young / ice micro young for "rigid" floors [-] (choice: ~2x bond stiffness)


def gravity_vector(g, tilt):
    """Gravity of magnitude g [m/s^2] tilted by ``tilt`` [rad] from -z towards +x."""
    return np.array([g * math.sin(tilt), 0.0, -g * math.cos(tilt)])


def floor_springs(vals, micro):
    """(kn, ks) of one particle-floor contact [N/m], or None without a floor."""
    kind = vals["floor"]
    if kind == "none":
        return None
    if kind == "soft":
        return vals["floor_kn"], vals["floor_ks"]
    Ef = RIGID_FLOOR_FACTOR * micro.young
    kn = 2 * micro.young * micro.radius * Ef * micro.radius / (micro.young * micro.radius + Ef * micro.radius)
    return kn, micro.poisson * kn


def stable_timestep(packing, micro, vals):
    """Stability limit 2/omega_max of the bonded block with its floor contacts [s]."""
    ground = None
    fk = floor_springs(vals, micro)
    if fk is not None:
        z = packing.pos[:, 2]
        bottom = np.where(z < z.min() + 0.25 * packing.a)[0]
        ground = [(bottom, (0.0, 0.0, 1.0), fk[0], fk[1])]
    K = stiffness.assemble_stiffness(packing.pos, packing.bonds, micro.kn, micro.ks, micro.kr,
                                     micro.ktw, micro.radius, packing.dim, ground=ground)
    n = packing.n
    mvec = stiffness.mass_vector(np.full(n, micro.mass), np.full(n, micro.inertia), packing.dim)
    # a block without bonds (one particle, a loose pile) is still limited by a two-particle collision
    omega = max(stiffness.max_frequency(K, mvec), math.sqrt(2.0 * micro.kn / micro.mass))
    return 2.0 / omega


def porosity_mask(n, porosity, seed):
    """Which of n bonds (in sorted (i, j) order) the porosity breaks at start: each with probability
    ``porosity``, seeded (HiDEM's porosity, engines/yade/block.py bond)."""
    if porosity <= 0:
        return np.zeros(n, bool)
    return np.random.default_rng(seed).random(n) < porosity


def weibull_factors(n, m, seed):
    """n bond-strength factors from a Weibull distribution of modulus m, mean 1
    (stream seeded apart from the porosity draw, so each knob keeps the other's)."""
    rng = np.random.default_rng([seed, 7])
    return rng.weibull(m, n) / math.gamma(1.0 + 1.0 / m)


def cryostatic_bond_force(p, cell_volume, a, dim):
    """Compressive force [N] in every bond of a lattice under the isotropic stress -p.

    For a lattice whose interior particle stands for ``cell_volume`` and has
    N_b = 6 (2D triangular) or 12 (3D HCP) bonds of length a, the virial stress is
    sigma = (1/V) sum_{N_b/2 bonds} f a n(x)n, and sum_{N_b} n(x)n = (N_b/dim) I, so an
    isotropic -p needs f = 2 dim p V / (N_b a)."""
    nb = 6 if dim == 2 else 12
    return 2.0 * dim * np.asarray(p) * cell_volume / (nb * a)


def cryostatic_pressure(z, layers, rho, g, level=None, rho_w=0.0, radius=0.0):
    """Isotropic pressure the lattice carries in creep-relaxed (cryostatic) ice [Pa].

    Ice whose deviatoric stresses have relaxed by creep is at sigma = -rho g depth I.
    Buoyancy is a body force in this model, so the lattice carries the effective
    stress.  Summed over the particle layers above z (heights ``layers``, spacing
    h): p(z) = g h sum_{z_k > z} (rho - rho_w f_k), f_k the submerged fraction of a
    sphere of ``radius`` centred at z_k (the water engine's cap rule), so each layer's
    net weight is carried exactly.  Clipped at 0 (never tension)."""
    layers = np.sort(np.asarray(layers, dtype=float))
    h = float(np.diff(layers).mean()) if len(layers) > 1 else 2.0 * radius
    if level is not None:
        f = submerged_fraction(layers, level, radius)
    else:
        f = np.zeros_like(layers)
    net = g * h * (rho - rho_w * f)                  # per layer [Pa]
    above = np.concatenate([np.cumsum(net[::-1])[::-1], [0.0]])   # above[k] = sum over layers >= k
    k = np.searchsorted(layers, np.asarray(z, dtype=float), side="right")
    return np.clip(above[k], 0.0, None)
