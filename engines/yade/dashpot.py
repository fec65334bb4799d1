"""Contact dashpots: the paper's collision damping C' on relative velocities.

YADE 2023.02a's cohesive law has no viscous term, and NewtonIntegrator's local
damping acts on each particle's absolute motion: it damps the slow global modes
of a block (gravity loading, the release of a face) as strongly as the fast
modes of a single contact.  The paper's C' (Sect. 2: "damping coefficient for
inelastic collisions", gamma_ij = 1 for particles in contact) acts on the
relative velocity of touching pairs, so a mode's damping ratio grows with its
frequency and slow motion is left almost undamped.

This engine applies, every step, F_i = C' [(v_j - v_i) . n] n on both particles
of every touching pair (bonded or not; n the unit vector between centres), or with
``dashpot_mode=full`` F_i = C' (v_j - v_i), the whole relative velocity as Eq. 1 writes
it and HiDEM applies it (it also damps shear between neighbours), with
the velocities of the last step taken from positions (leapfrog: exact).  The
pair list is refreshed every ``refresh`` steps from YADE's real interactions.
It runs as a PyRunner placed between the interaction loop and the integrator
(forces added with O.forces.addF), over numpy arrays; cost is reported
(``wall_per_step_s``).
"""
import time

import numpy as np

from ..model.dashpot import dashpot_forces
from .block import vector_rows


class Dashpot:
    name = "dashpot"

    def __init__(self, sim, c, refresh=20, full=False):
        self.O = sim.O
        self.runner = sim.runner
        self.n = sim.setup.packing.n
        self.c = float(c)
        self.full = bool(full)
        self.K = 1
        self.refresh = int(refresh)
        self.pairs = np.empty((0, 2), dtype=np.int64)
        self.last_refresh = -10 ** 9
        self.x_prev = None
        self.calls, self.wall = 0, 0.0

    def _pairs(self):
        n = self.n
        p = [(i.id1, i.id2) for i in self.O.interactions if i.isReal and i.id1 < n and i.id2 < n]
        self.pairs = np.array(p, dtype=np.int64).reshape(-1, 2)
        self.last_refresh = self.O.iter

    def step(self):
        t0 = time.perf_counter()
        O = self.O
        x = self.runner.step_positions()
        if self.x_prev is None or O.dt <= 0:
            self.x_prev = x
            return
        if O.iter - self.last_refresh >= self.refresh:
            self._pairs()
        v = (x - self.x_prev) / O.dt
        self.x_prev = x
        if len(self.pairs):
            F = dashpot_forces(x, v, self.pairs, self.c, self.full)
            add = O.forces.addF
            for k, fk in enumerate(vector_rows(F)):
                add(k, fk)
        self.calls += 1
        self.wall += time.perf_counter() - t0

    def state(self):
        return {"x_prev": None if self.x_prev is None else self.x_prev.tolist()}

    def set_state(self, s):
        self.x_prev = None if s["x_prev"] is None else np.array(s["x_prev"])
        self._pairs()

    def report(self):
        return {"c_N_s_per_m": self.c, "mode": "full" if self.full else "normal", "refresh": self.refresh, "calls": self.calls,
                "wall_per_step_s": self.wall / max(1, self.calls)}


def engine(sim, refresh=20):
    """The contact dashpot of C' = ``contact_damping``, a PyRunner every step, or None when the
    scene has none (``dashpot=0`` or C' = 0).  Place it between the interaction loop and the
    integrator: its forces must be added after the contact law and before NewtonIntegrator
    of the same step."""
    v = sim.vals
    if not (v.get("dashpot", False) and v["contact_damping"] > 0):
        return None
    d = Dashpot(sim, v["contact_damping"], refresh, v.get("dashpot_mode", "normal") == "full")
    runner = sim.py_engine(d)
    d._pairs()
    d.x_prev = sim.runner.positions()
    sim.runner.info["dashpot"] = d.report()
    return runner
