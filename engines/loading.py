"""Boundary conditions and strain measurement for verification scenes.

Grips are the end faces of a block (the first/last particle of every row);
forces use YADE's permanent forces (``O.forces.setPermF``, applied in C++ every
step; they are not saved by O.save, so scenes re-apply them on restart), and
prescribed motion uses ``blockedDOFs`` with a set velocity.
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


def block_dofs(O, ids, dofs, dim):
    """Add blocked dofs (a string of xyzXYZ) to bodies, keeping the 2D ones."""
    base = "yXZ" if dim == 2 else ""
    for i in ids:
        s = O.bodies[int(i)].state
        s.blockedDOFs = "".join(sorted(set(base + dofs + s.blockedDOFs), key="xyzXYZ".index))


def set_perm_force(O, ids, total):
    """Spread a total force vector [N] equally over bodies as permanent forces."""
    f = np.asarray(total, float) / len(ids)
    for i in ids:
        O.forces.setPermF(int(i), tuple(f))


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


def affine_grip_velocity(O, pos, ids, rate, x_centre):
    """Give gripped bodies the x-velocity of a uniform strain rate about x_centre."""
    for i in ids:
        O.bodies[int(i)].state.vel = (rate * (pos[int(i), 0] - x_centre), 0, 0)


def face_force(O, ids, axis=0):
    """Sum of contact forces on bodies along an axis [N] (reaction of a grip)."""
    return float(sum(O.forces.f(int(i))[axis] for i in ids))
