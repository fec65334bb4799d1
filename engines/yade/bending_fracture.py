"""HiDEM's fracture rule in YADE (``fracture_rule=hidem``): bonds break on stretch plus bending, never on shear.

YADE 2023.02a's fragile cohesive law breaks a bond in tension or in shear, never by its bending moment
(tests/test_bond_bending.py).  HiDEM (the paper's code) breaks a bond when stretch + 0.05 m x |relative
rotation| exceeds its strength, with no shear term (engines/model/fracture.py).  Under this rule the engine
takes fracture away from YADE's law: when the scene is built it records, for every intact ice bond, its rest
length (r1 + r2 - unp: the length at which the law's normal force is zero), its strength as a stretch
(normalAdhesion / kn, which carries the bond's Weibull factor: at zero bending the rule breaks a bond exactly
where the law would in tension) and its bending reference (the two particles' angle difference), and sets both
adhesions to ``HELD`` so that the law never breaks it.  Every step (a PyRunner placed before the interaction
loop, so that the same step's law already sees a broken bond as broken) it computes each bond's load from the
particles' positions (read in bulk) and rotation angles about y (2D scenes: read per particle), breaks those
above their strength (engines/yade/block.py break_bond: the state the law leaves after a failure), and
forgets them.  With ``fracture_start`` > 0 it checks nothing before that time: the settled start under this
rule.  The recorded bonds are the engine's checkpoint state, so a killed run resumes with them.

Cost: one pass over the bonds every step, reported as ``wall_per_step_s`` with the largest load / strength seen
(``peak_utilisation``).
"""
import time

import numpy as np

from ..model.creep import wrap_angle
from ..model.fracture import bond_load, breaking
from .block import break_bond, intact_bonds, particle_angles_2d, particle_positions
from .fracture_start import HELD


class BendingFracture:
    name = "bending_fracture"

    def __init__(self, O, n, arm, t_start=0.0, positions=None):
        self.O = O
        self.positions = positions or (lambda: particle_positions(self.n))
        self.n = int(n)
        self.arm = float(arm)
        self.t_start = float(t_start)
        self.K = 1
        self.ij = np.empty((0, 2), dtype=np.int64)
        self.rest = self.strength = self.beta = np.empty(0)
        self.objs = None
        self.states = None
        self.calls, self.wall, self.broken, self.peak = 0, 0.0, 0, 0.0

    def _angles(self):
        if self.states is None:
            self.states = [self.O.bodies[b].state for b in range(self.n)]
        return particle_angles_2d(self.states)

    def hold(self):
        """Record every intact ice bond and make it unbreakable by YADE's law; returns how many."""
        rows = []
        for i in intact_bonds(self.O, self.n):
            ph, g = i.phys, i.geom
            rows.append((i.id1, i.id2, g.refR1 + g.refR2 - ph.unp, ph.normalAdhesion / ph.kn))
            ph.normalAdhesion = HELD
            ph.shearAdhesion = HELD
        rows.sort()
        self.ij = np.array([r[:2] for r in rows], dtype=np.int64).reshape(-1, 2)
        self.rest = np.array([r[2] for r in rows], dtype=float)
        self.strength = np.array([r[3] for r in rows], dtype=float)
        th = self._angles()
        self.beta = th[self.ij[:, 0]] - th[self.ij[:, 1]]
        self.objs = None
        return len(rows)

    def _objects(self):
        get = self.O.interactions.__getitem__
        out = np.empty(len(self.ij), dtype=object)
        out[:] = [get((int(a), int(b))) for a, b in self.ij]
        return out

    def loads(self):
        """Each recorded bond's load [m] now (HiDEM's stretch plus bending)."""
        x = self.positions()[:self.n, (0, 2)]
        th = self._angles()
        i, j = self.ij[:, 0], self.ij[:, 1]
        d = np.hypot(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1])
        return bond_load(d, self.rest, wrap_angle(th[i] - th[j] - self.beta), self.arm)

    def step(self):
        O = self.O
        if O.time + 0.5 * O.dt < self.t_start or not len(self.ij):
            return
        t0 = time.perf_counter()
        if self.objs is None:
            self.objs = self._objects()
        load = self.loads()
        u = load / self.strength
        self.peak = max(self.peak, float(u.max()))
        hit = breaking(load, self.strength)
        if hit.any():
            for i in self.objs[hit]:
                break_bond(i)
            keep = ~hit
            self.broken += int(hit.sum())
            self.ij, self.rest, self.strength = self.ij[keep], self.rest[keep], self.strength[keep]
            self.beta, self.objs = self.beta[keep], self.objs[keep]
        self.calls += 1
        self.wall += time.perf_counter() - t0

    def state(self):
        return {"t_start": self.t_start, "ij": self.ij.tolist(), "rest": self.rest.tolist(),
                "strength": self.strength.tolist(), "beta": self.beta.tolist(), "broken": self.broken,
                "peak": self.peak}

    def set_state(self, s):
        self.t_start = float(s["t_start"])
        self.ij = np.array(s["ij"], dtype=np.int64).reshape(-1, 2)
        self.rest, self.strength, self.beta = (np.array(s[k], dtype=float) for k in ("rest", "strength", "beta"))
        self.broken, self.peak, self.objs = int(s["broken"]), float(s["peak"]), None

    def report(self):
        return {"rule": "hidem", "bend_arm_m": self.arm, "t_start_s": self.t_start, "bonds_broken": self.broken,
                "peak_utilisation": self.peak, "calls": self.calls, "wall_per_step_s": self.wall / max(1, self.calls)}


def engine(sim):
    """The HiDEM-rule fracture engine (a PyRunner every step, to be placed before the interaction loop), or None
    under YADE's own rule (``fracture_rule=yade``).  On a fresh start it records and holds the bonds at once; on
    a restart the checkpoint state brings them back."""
    v = sim.vals
    if v.get("fracture_rule", "yade") != "hidem":
        return None
    f = BendingFracture(sim.O, sim.setup.packing.n, v["bend_arm"], v.get("fracture_start", 0.0),
                        sim.runner.step_positions)
    runner = sim.py_engine(f)
    if not sim.resumed:
        held = f.hold()
        sim.runner.info["bending_fracture"] = {"bonds_held": held, "held_adhesion_N": HELD, **f.report()}
    return runner
