"""Still water below a level (pure numpy): the submerged fraction of a sphere, buoyancy and
quadratic drag (paper Sect. 3, Fig. 2; engines/yade/water.py applies them in YADE)."""
import numpy as np

from .constants import RHO_AIR


def submerged_fraction(z, level, r):
    """Submerged volume fraction of spheres of radius r [m] centred at heights z [m] below a
    water surface at ``level`` [m]: the spherical cap h^2 (3r - h) / (4 r^3), h the depth of
    the sphere's bottom below the surface clipped to [0, 2r]."""
    h = np.clip(level - (z - r), 0.0, 2.0 * r)
    return h * h * (3.0 * r - h) / (4.0 * r ** 3)


def buoyancy_drag(pos, vel, level, r, V, area, rho_w, g, up, cd, air_drag):
    """Forces [N] on particles at ``pos`` moving at ``vel`` (None: no drag): buoyancy
    rho_w g V f along ``up`` (f the submerged fraction, V the volume a particle stands for)
    and drag -1/2 C_d area (rho_w f + rho_air (1 - f) if ``air_drag``) |v| v.
    Returns (forces, f)."""
    f = submerged_fraction(pos[:, 2], level, r)
    F = (rho_w * g * V * f)[:, None] * up[None, :]
    if vel is not None:
        speed = np.linalg.norm(vel, axis=1)
        k = 0.5 * cd * area * (rho_w * f + (RHO_AIR * (1.0 - f) if air_drag else 0.0))
        F -= (k * speed)[:, None] * vel
    return F, f
