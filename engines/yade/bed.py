"""A sloping bed with friction patches, and the overburden pressure on the upper edge
(paper Sect. 3, Figs. 5-7).

Slope frame: gravity is tilted by ``tilt`` from -z towards +x over a horizontal
floor (engines/yade/block.py), so +x is downslope and z is slope-normal.  Bed positions
``x`` are measured along the slope from the block's upper (upslope) vertical edge.

Bed (YADE-native, no per-step Python): the single floor box that block.build makes is
replaced by a row of fixed boxes that tile the bed along x, each with its own
``CohFrictMat``: anchors get ``anchor_friction``, the rest ``floor_friction``
(0 by default: the frictionless bed).  The contact friction of each ice-box pair is
set by the interaction functor's ``MatchMaker`` (ice material x box material), so
a contact takes the friction of the box it touches, the C++ law does the rest and
the boxes survive ``O.save``/``O.load``.  A particle crossing a seam touches the
box corner edge-on for a negligible distance (a sphere overlapping a box by delta
touches its neighbour only within sqrt(2 r delta) of the seam).  All boxes have
the stiffness of block.build's floor (rigid or soft), which the dt guard uses.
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

from ..model.bed import APRON_A, overburden_forces, tiles
from ..model.ice import gravity_vector
from .block import ICE_LABEL


def install_bed(sim, anchors):
    """Replace block.build's floor box by the patched bed.  Returns the tile list."""
    from yade import utils
    from yade.wrapper import CohFrictMat, MatchMaker
    O, v, pk = sim.O, sim.vals, sim.setup.packing
    fid = sim.h.get("floor_id")
    old = O.bodies[fid]
    fm = old.material
    centre, ext = old.state.pos, old.shape.extents
    O.bodies.erase(fid)
    x0 = float(pk.pos[:, 0].min() - 0.5 * pk.a)       # the block's upper edge
    x_lo, x_hi = x0 - APRON_A * pk.a, x0 + v["bed_length"]
    free_mu = 0.0 if v["floor"] == "frictionless" else v["floor_friction"]
    ice_id = [m.id for m in O.materials if m.label == ICE_LABEL][0]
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
        g = np.asarray(gravity_vector(v["g"], v["tilt"]))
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
