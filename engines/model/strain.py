"""Grip faces and strain measurement of a bar (pure numpy, no YADE).

Grips are the end faces of a block (the end particles of every row); strains are
least-squares slopes of displacement against position over the bar's middle third.
"""
import numpy as np


def face(pos, a, side, depth=0.75):
    """Indices of the particles on the x-min ("left") or x-max ("right") face:
    the end particle of every row (rows are staggered by a/2, so the face is two
    columns deep).  Grips that move these affinely (``affine_grip_velocity``)
    keep the whole bar in uniform strain."""
    x = pos[:, 0]
    if side == "left":
        return np.where(x < x.min() + depth * a)[0]
    return np.where(x > x.max() - depth * a)[0]


def slope(coord, disp, mask):
    """Least-squares d(disp)/d(coord) over the masked particles (a strain).  Written out as
    sums rather than np.polyfit, whose LAPACK solve differs in the last bits between CPUs'
    kernels: the timeseries columns it feeds are then the same on every x86-64."""
    x, y = np.asarray(coord, float)[mask], np.asarray(disp, float)[mask]
    dx = x - x.mean()
    return float((dx * (y - y.mean())).sum() / (dx * dx).sum())


def middle(pos, axis=0, fraction=1.0 / 3.0):
    x = pos[:, axis]
    c = 0.5 * (x.min() + x.max())
    return np.abs(x - c) < 0.5 * fraction * (x.max() - x.min())


def strains(pos0, pos, dim):
    """Axial and transverse strains of the middle third of a bar along x."""
    u = pos - pos0
    m = middle(pos0)
    out = {"eps_x": slope(pos0[:, 0], u[:, 0], m), "eps_z": slope(pos0[:, 2], u[:, 2], m)}
    if dim == 3:
        out["eps_y"] = slope(pos0[:, 1], u[:, 1], m)
    return out


def transverse_anchor(pos, ids, dim):
    """Bodies of a face that pin its rigid transverse motion: the one nearest the
    face centre (all transverse dofs) and, in 3D, the one farthest from it in z
    (y only, against rotation about x)."""
    p = pos[ids]
    c = ids[np.argmin(np.linalg.norm(p[:, 1:] - p[:, 1:].mean(0), axis=1))]
    if dim == 2:
        return [(c, "z")]
    far = ids[np.argmax(np.abs(p[:, 2] - pos[c, 2]))]
    return [(c, "yz"), (far, "y")]
