"""The stability guard's rules, as functions of the run's state (no YADE): the kinetic-energy
bound a run may not exceed, and the checks that stop a run as unstable.

Each check raises :class:`Unstable` with a one-line reason; the runner
(engines/run/runner.py) marks the run failed and the scene exits with 3.
"""
import math

import numpy as np

OVERLAP_MAX = 0.5      # largest overlap / radius a record may show [-] (choice: half a radius)


class Unstable(Exception):
    """The run's state went bad (non-finite, out of the domain, energy above the bound)."""


def energy_bound(ekin, eel, bond_energy_max, total_mass, g, extent, extra=0.0, p_wave_speed=1000.0):
    """Largest kinetic energy the run may reach before it is called unstable [J]: ten times the
    energy present at start and the most the intact bonds can store (released by fracture),
    plus twice what gravity can release over the domain height ``extent`` [m], plus what scene
    engines declare they can add (``extra``), plus a floor of 1e-9 M c_p^2 for a block at rest."""
    floor = 1e-9 * total_mass * p_wave_speed ** 2
    return 10.0 * (ekin + eel + bond_energy_max) + 2.0 * total_mass * g * extent + extra + floor


AVAILABLE_MARGIN = 0.1   # relative allowance on the available energy for the integration error [-] (the
#                          stability judge's MARGIN: an undamped vibration reaches 1.013 of it at the dt limit)


def available_energy(ekin, eel, prestress, mass, pos, gravity, lo, hi, extra=0.0):
    """The most kinetic energy a run without open external work can reach [J]: (1 + AVAILABLE_MARGIN)
    times what it has at start (kinetic ``ekin``, elastic ``eel``, a prestress's ``prestress``) plus
    what gravity can release while every particle stays in the box (lo, hi) (sum_i m_i g.(c - p_i),
    c the box corner lowest in gravity's potential) plus what scene engines declare (``extra``).
    Local damping, drag, dashpots, fracture and melting only remove energy; a scene whose loads or
    grips do work (permanent forces, prescribed velocities) or whose rest lengths change (creep) is
    judged by energy_bound alone."""
    g = np.asarray(gravity, dtype=float)
    corner = np.where(g > 0, np.asarray(hi, dtype=float), np.asarray(lo, dtype=float))
    release = float((np.asarray(mass, dtype=float)[:, None] * g[None, :] * (corner[None, :] - np.asarray(pos))).sum())
    return (1.0 + AVAILABLE_MARGIN) * (ekin + eel + prestress + max(release, 0.0) + extra)


def check_energy(ekin, bound, t, where, dt):
    """Stop on a non-finite kinetic energy or one above the bound."""
    if not math.isfinite(ekin):
        raise Unstable(f"non-finite kinetic energy at t={t:.6g} s ({where})")
    if ekin > bound:
        raise Unstable(f"kinetic energy {ekin:.3g} J exceeds the bound {bound:.3g} J at t={t:.6g} s "
                       f"({where}): the integration is unstable (dt={dt:.3g} s)")


def check_domain(pos, domain, t, step):
    """Stop on non-finite positions or a particle outside the box (lo, hi)."""
    if not np.isfinite(pos).all():
        raise Unstable(f"non-finite positions at t={t:.6g} s")
    lo, hi = domain
    if (pos < lo).any() or (pos > hi).any():
        raise Unstable(f"particles left the domain at t={t:.6g} s (step {step})")


def check_record(row, worst_overlap, t):
    """Stop on a non-finite value in a timeseries row or an overlap beyond OVERLAP_MAX radii."""
    if not all(math.isfinite(v) for v in row.values()):
        raise Unstable(f"non-finite value in the record at t={t:.6g} s")
    if worst_overlap > OVERLAP_MAX:
        raise Unstable(f"overlap of {worst_overlap:.2f} radii at t={t:.6g} s (bound {OVERLAP_MAX:g})")
