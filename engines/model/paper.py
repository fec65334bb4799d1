"""The reference values of Åström et al. (2013, The Cryosphere Discuss. 7, 921-941) that the
project compares against, each defined once with the section or figure it comes from.
"""

RHO_ICE = 1000.0              # ice density the paper uses [kg/m^3] (Sect. 3)
TAU_SURGE = 2.3               # fragment-size exponent of the surging block's debris [-] (Fig. 3B)
SURGE_M_PER_DAY = 5.0         # order of the surge speed [m/day] (Fig. 5)
CALVING_DURATION_S = (10.0, 20.0)   # duration of the calving event [s] (Fig. 2)


def tau_calving(dim):
    """Crack branching-merging exponent of the calving fragment sizes, n(s) ~ s^-tau exp(-s/s0)
    with tau = (2D - 1)/D: 1.5 in 2D, 5/3 in 3D (Eq. 2, Fig. 3A)."""
    D = float(dim)
    if D <= 0:
        raise ValueError("dimension D must be > 0")
    return (2.0 * D - 1.0) / D
