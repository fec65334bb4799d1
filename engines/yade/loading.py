"""Boundary conditions for verification scenes: blocked dofs, permanent forces, grip velocities.

Grips are the end faces of a block (the first/last particle of every row);
forces use YADE's permanent forces (``O.forces.setPermF``, applied in C++ every
step; they are not saved by O.save, so scenes re-apply them on restart), and
prescribed motion uses ``blockedDOFs`` with a set velocity.  Which particles form
a grip and how strain is measured: engines/model/strain.py.
"""
import numpy as np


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


def affine_grip_velocity(O, pos, ids, rate, x_centre):
    """Give gripped bodies the x-velocity of a uniform strain rate about x_centre."""
    for i in ids:
        O.bodies[int(i)].state.vel = (rate * (pos[int(i), 0] - x_centre), 0, 0)


def face_force(O, ids, axis=0):
    """Sum of contact forces on bodies along an axis [N] (reaction of a grip)."""
    return float(sum(O.forces.f(int(i))[axis] for i in ids))
