"""Contact dashpots on relative velocities (pure numpy): the paper's collision damping C'
(Sect. 2) as a force c (v_rel . n) n on each pair; engines/yade/dashpot.py adds them in YADE."""
import numpy as np


def dashpot_forces(x, v, pairs, c, full=False):
    """Net dashpot force [N] on each of the ``len(x)`` particles: for every pair (i, j) a force
    c ((v_j - v_i) . n) n on i and its opposite on j, n the unit vector from i to j; with ``full``,
    c (v_j - v_i) (the whole relative velocity, Eq. 1's C' r_ij)."""
    m = len(x)
    i, j = pairs[:, 0], pairs[:, 1]
    if full:
        f = c * (v[j] - v[i])
    else:
        d = x[j] - x[i]
        n = d / np.linalg.norm(d, axis=1)[:, None]
        f = (c * ((v[j] - v[i]) * n).sum(1))[:, None] * n
    return np.column_stack([np.bincount(i, f[:, a], m) - np.bincount(j, f[:, a], m) for a in range(3)])
