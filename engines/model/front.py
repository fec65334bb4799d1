"""Geometry of a calving front (pure numpy, no YADE): a waterline notch cut into the
packing, and a sea floor that steps down under the front (issue 16's changes to the
paper's Fig. 2 block; engines/yade/bed_drop.py puts the floor into YADE).

The front is the block's +x face (``front_face``: the rows' outermost centres + a/2, averaged).

* Notch (melt undercut at the waterline): every particle whose centre lies less than
  ``depth`` behind the face and less than ``height``/2 from the water level is removed
  before the block is bonded, so the notch is a rectangle of depth x height in the
  x-z plane (all y in 3D), resolved to whole particles.
* Bed drop: the floor under the block ends ``drop_x`` behind the face; from there on
  (+x) it lies ``drop_z`` lower, so the front ``drop_x`` of the block stands over
  deeper water, held only by its bonds to the grounded part and its buoyancy.
* Surface crevasse: a vertical crack ``x_behind`` behind the face, open from the top
  surface down to ``depth``: every bond that crosses the plane x = face - x_behind with
  its midpoint less than ``depth`` below the top surface (the highest centre + a/2) is
  cut before t = 0.  The particles stay (a crack of zero width: its faces touch and
  slide by friction), so the crack tip is as sharp as the lattice allows.
"""
import numpy as np


def front_face(pos, a):
    """x of the block's front (+x) face [m]: the outermost particle centre of each row
    (particles grouped by z to a/4, and by y in 3D) plus a/2, averaged over the rows
    (the triangular lattice's rows end half a particle apart)."""
    pos = np.asarray(pos, float)
    key = np.round(pos[:, 1:3] / (0.25 * a)).astype(np.int64)
    _, row = np.unique(key, axis=0, return_inverse=True)
    row = row.ravel()
    xmax = np.full(row.max() + 1, -np.inf)
    np.maximum.at(xmax, row, pos[:, 0])
    return float(xmax.mean() + 0.5 * a)


def notch_mask(pos, a, level, depth, height):
    """Boolean mask of the particles inside the waterline notch (True = removed).

    pos: (N, 3) centres [m]; level: water level [m] (same z as pos); depth: horizontal
    extent behind the front face [m]; height: vertical extent centred on the level [m].
    depth or height 0: no particle is removed."""
    pos = np.asarray(pos, float)
    if depth <= 0 or height <= 0:
        return np.zeros(len(pos), bool)
    x_face = front_face(pos, a)
    return (pos[:, 0] > x_face - depth) & (np.abs(pos[:, 2] - level) < 0.5 * height)


def step_floor(x_lo, x_hi, x_step, z_top, drop_z):
    """The two floor pieces of a bed that drops by ``drop_z`` at ``x_step``:
    [(x0, x1, z_top_of_piece), ...] covering [x_lo, x_hi] (the upper piece behind the
    step, the lower one in front).  A step outside (x_lo, x_hi) leaves one piece."""
    if not x_lo < x_step < x_hi:
        return [(x_lo, x_hi, z_top if x_step >= x_hi else z_top - drop_z)]
    return [(x_lo, x_step, z_top), (x_step, x_hi, z_top - drop_z)]


def crevasse_mask(pos, bonds, a, x_behind, depth):
    """Boolean mask over ``bonds`` ((M, 2) particle index pairs) of the bonds the surface
    crevasse cuts (True = cut).

    pos: (N, 3) centres [m]; x_behind: the crack's distance behind the front face [m];
    depth: its depth below the top surface [m].  x_behind or depth 0: nothing is cut."""
    pos = np.asarray(pos, float)
    bonds = np.asarray(bonds, np.int64).reshape(-1, 2)
    if x_behind <= 0 or depth <= 0 or not len(bonds):
        return np.zeros(len(bonds), bool)
    xc = front_face(pos, a) - x_behind
    top = float(pos[:, 2].max()) + 0.5 * a
    xi, xj = pos[bonds[:, 0], 0], pos[bonds[:, 1], 0]
    crosses = (np.minimum(xi, xj) < xc) & (np.maximum(xi, xj) >= xc)
    zmid = 0.5 * (pos[bonds[:, 0], 2] + pos[bonds[:, 1], 2])
    return crosses & (zmid > top - depth)
