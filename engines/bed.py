"""A sloping bed with friction patches, and the overburden pressure on the upper edge
(paper Sect. 3, Figs. 5-7).

Slope frame: gravity is tilted by ``tilt`` from -z towards +x over a horizontal
floor (engines/ice.py), so +x is downslope and z is slope-normal.  Bed positions
``x`` are measured along the slope from the block's upper (upslope) vertical edge.

Bed (YADE-native, no per-step Python): the single floor box that ice.build makes is
replaced by a row of fixed boxes that tile the bed along x, each with its own
``CohFrictMat``: anchors get ``anchor_friction``, the rest ``floor_friction``
(0 by default: the frictionless bed).  The contact friction of each ice-box pair is
set by the interaction functor's ``MatchMaker`` (ice material x box material), so
a contact takes the friction of the box it touches, the C++ law does the rest and
the boxes survive ``O.save``/``O.load``.  A particle crossing a seam touches the
box corner edge-on for a negligible distance (a sphere overlapping a box by delta
touches its neighbour only within sqrt(2 r delta) of the seam).  All boxes have
the stiffness of ice.build's floor (rigid or soft), which the dt guard uses.
The bed runs from 10 a upslope of the block's edge to ``bed_length`` downslope.

Overburden: the ice upstream (a slab of the same thickness) presses on the upper
vertical edge with the hydrostatic pressure p(d) = f rho g cos(tilt) d, d the
slope-normal depth below the block's top face.  Every row of the edge (the most
upslope particle of each row) gets the exact integral of p over its share of the
face (between the midpoints to the neighbouring rows, the outer rows to the
faces), times the width, as a permanent force along +x (``O.forces.setPermF``),
so the forces sum to f rho g cos(tilt) H^2/2 W exactly.  The forces stay on the
same particles and keep their direction.  Permanent forces are not saved by
``O.save``: the engine's checkpoint state re-applies them after a restart.
"""
import math

import numpy as np

from . import ice, material

APRON_A = 10.0     # frictionless bed upslope of the block, in particle diameters


# ---------------------------------------------------------------- pure helpers
def anchor_intervals(L, top, fraction, count, extra=()):
    """Anchored intervals [(x0, x1), ...] along the bed (from the upper edge).

    ``top`` metres from the upper edge, then ``fraction`` of the rest of the base
    (top .. L) in ``count`` equal patches, each centred in one of ``count`` equal
    parts (fraction 1: the whole base), plus the ``extra`` flat list of pairs."""
    iv = []
    if top > 0:
        iv.append((0.0, float(top)))
    lower = L - top
    if fraction > 0 and lower > 0:
        part = lower / count
        w = fraction * part
        for k in range(count):
            c = top + (k + 0.5) * part
            iv.append((c - 0.5 * w, c + 0.5 * w))
    ex = list(extra)
    for k in range(0, len(ex) - 1, 2):
        iv.append((float(ex[k]), float(ex[k + 1])))
    return merge(iv)


def merge(iv):
    out = []
    for a, b in sorted(iv):
        if out and a <= out[-1][1] + 1e-9:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def check(vals, L):
    """Raise ValueError((param, message)) for an inconsistent bed."""
    if vals["floor"] == "none":
        raise ValueError(("floor", "the slope needs a bed (rigid, frictionless or soft)"))
    if vals["anchor_top"] > L:
        raise ValueError(("anchor_top", f"{vals['anchor_top']:g} m is longer than the block ({L:g} m)"))
    ex = vals["anchors"]
    if len(ex) % 2:
        raise ValueError(("anchors", "needs pairs x0,x1 (an even number of values)"))
    for k in range(0, len(ex), 2):
        a, b = ex[k], ex[k + 1]
        if not a < b:
            raise ValueError(("anchors", f"interval [{a:g}, {b:g}] m is empty or reversed"))
        if a < 0 or b > vals["bed_length"]:
            raise ValueError(("anchors", f"interval [{a:g}, {b:g}] m lies outside the bed "
                                         f"[0, {vals['bed_length']:g}] m"))
    if vals["bed_length"] < L:
        raise ValueError(("bed_length", f"{vals['bed_length']:g} m is shorter than the block ({L:g} m)"))


def tiles(x_lo, x_hi, anchors):
    """Bed tiles [(x0, x1, anchored)] covering [x_lo, x_hi] (anchors clipped)."""
    cuts = [(max(a, x_lo), min(b, x_hi)) for a, b in anchors if b > x_lo and a < x_hi]
    out, x = [], x_lo
    for a, b in cuts:
        if a > x + 1e-9:
            out.append((x, a, False))
        out.append((a, b, True))
        x = b
    if x < x_hi - 1e-9:
        out.append((x, x_hi, False))
    return out


def overburden_forces(pos, a, z_bottom, z_top, width, rho, g_normal, factor=1.0):
    """(ids, Fx) of the edge particles: the most upslope particle of each row
    (rows = distinct z; in 3D distinct (y, z) lines, sharing their row's force).

    Fx = factor rho g_normal W int p over the row's share of [z_bottom, z_top];
    the total is factor rho g_normal W (z_top - z_bottom)^2 / 2."""
    pos = np.asarray(pos, float)
    key_z = np.round(pos[:, 2] / (0.05 * a)).astype(np.int64)
    zs = np.unique(key_z)
    ids, fx = [], []
    zc = np.array([pos[key_z == k, 2].mean() for k in zs])
    edges = np.concatenate([[z_bottom], 0.5 * (zc[1:] + zc[:-1]), [z_top]])
    depth = z_top - edges
    for j, k in enumerate(zs):
        row = np.nonzero(key_z == k)[0]
        F = 0.5 * factor * rho * g_normal * width * (depth[j] ** 2 - depth[j + 1] ** 2)
        key_y = np.round(pos[row, 1] / (0.05 * a)).astype(np.int64)
        lines = np.unique(key_y)
        for ky in lines:
            sel = row[key_y == ky]
            ids.append(int(sel[np.argmin(pos[sel, 0])]))
            fx.append(F / len(lines))
    return np.array(ids, dtype=np.int64), np.array(fx)


# ---------------------------------------------------------------- YADE side
def install_bed(sim, anchors):
    """Replace ice.build's floor box by the patched bed.  Returns the tile list."""
    from yade import utils
    from yade.wrapper import CohFrictMat, MatchMaker
    O, v, pk, mp = sim.O, sim.vals, sim.setup.packing, sim.setup.micro
    fid = sim.h.get("floor_id")
    old = O.bodies[fid]
    fm = old.material
    centre, ext = old.state.pos, old.shape.extents
    O.bodies.erase(fid)
    x0 = float(pk.pos[:, 0].min() - 0.5 * pk.a)       # the block's upper edge
    x_lo, x_hi = x0 - APRON_A * pk.a, x0 + v["bed_length"]
    free_mu = 0.0 if v["floor"] == "frictionless" else v["floor_friction"]
    ice_id = [m.id for m in O.materials if m.label == ice.ICE_LABEL][0]
    mats = {}
    for anchored in (False, True):
        mu = v["anchor_friction"] if anchored else free_mu
        m = CohFrictMat(young=fm.young, poisson=fm.poisson, density=fm.density, frictionAngle=math.atan(mu),
                        isCohesive=False, momentRotationLaw=False,
                        label="bed_anchor" if anchored else "bed_free")
        mats[anchored] = (O.materials.append(m), m, mu)
    matches = [(ice_id, ice_id, math.atan(v["friction"]))]
    matches += [(ice_id, mid, math.atan(mu)) for mid, _, mu in mats.values()]
    sim.h["ip2"].frictAngle = MatchMaker(matches=matches, algo="min")
    tl = tiles(x_lo - x0, x_hi - x0, [(a, b) for a, b in anchors])
    ids = []
    for a, b, anchored in tl:
        half = (0.5 * (b - a), ext[1], ext[2])
        c = (x0 + 0.5 * (a + b), centre[1], centre[2])
        ids.append(O.bodies.append(utils.box(c, half, fixed=True, material=mats[anchored][1])))
    sim.bed_ids = ids
    return tl


class Overburden:
    """Permanent forces on the upper edge (no PyRunner: set once, re-applied on restart)."""
    name = "overburden"

    def __init__(self, sim, factor):
        v, pk = sim.vals, sim.setup.packing
        self.O = sim.O
        g = np.asarray(ice.gravity_vector(v["g"], v["tilt"]))
        self.g_normal = abs(g[2])
        z_bottom = float(pk.pos[:, 2].min() - 0.5 * pk.a)
        self.H = pk.size[2]
        self.W = pk.size[1]
        self.ids, self.fx = overburden_forces(pk.pos, pk.a, z_bottom, z_bottom + self.H, self.W, v["rho"],
                                              self.g_normal, factor)
        self.factor = factor
        self.total_analytic = 0.5 * factor * v["rho"] * self.g_normal * self.H ** 2 * self.W
        self.apply()

    def apply(self):
        for i, f in zip(self.ids, self.fx):
            self.O.forces.setPermF(int(i), (float(f), 0.0, 0.0))

    def applied_total(self):
        """Sum of the x components of the permanent forces YADE holds [N]."""
        return float(sum(self.O.forces.permF(int(i))[0] for i in self.ids))

    def state(self):
        return {"ids": self.ids.tolist(), "fx": self.fx.tolist()}

    def set_state(self, s):
        self.ids, self.fx = np.array(s["ids"], dtype=np.int64), np.array(s["fx"])
        self.apply()

    def report(self):
        return {"factor": self.factor, "edge_particles": int(len(self.ids)), "height_m": self.H, "width_m": self.W,
                "total_analytic_N": self.total_analytic, "total_applied_N": float(self.fx.sum()),
                "per_unit_width_N_per_m": self.total_analytic / self.W}


def install_overburden(sim, factor):
    """Apply the overburden (start and restart: O.load drops permanent forces)."""
    ob = Overburden(sim, factor)
    sim.engines[ob.name] = ob
    # work the edge forces can do over the domain (energy bound of the guard)
    lo, hi, _ = sim.setup.domain()
    sim.runner.energy_sources.append(lambda: 2.0 * ob.total_analytic * float(hi[0] - lo[0]))
    sim.runner.info["overburden"] = ob.report()
    return ob
