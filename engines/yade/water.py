"""Still water below a level: buoyancy and quadratic drag (paper Sect. 3, Fig. 2).

No fluid dynamics.  Every K steps (a YADE ``PyRunner``) the engine computes, from
the particle positions (a fast bulk read), for each particle

* its submerged fraction f = h^2 (3r - h) / (4 r^3) -- the cap of a sphere of
  radius r immersed to depth h, so the force is continuous across the waterline;
* buoyancy  rho_w g V f  upwards, V the volume the particle stands for (its
  lattice cell, the same volume its mass is computed from, so a block of density
  rho_i floats with the draft rho_i/rho_w of its height);
* drag  -1/2 rho_w C_d a^2 f |v| v  (and, with ``air_drag``, the same with the
  air density and 1 - f), v the mean velocity since the last pass (from the
  positions, so no per-body velocity read is needed);

and hands the sum to YADE as a permanent force (``O.forces.setPermF``), which the
C++ loop applies every step until the next pass.  Only forces that changed are
re-sent.  Permanent forces are not saved by ``O.save``: the engine's checkpoint
state holds them and re-applies them on restart.
"""
import time

import numpy as np

from ..model.water import buoyancy_drag
from .block import vector_rows


class Water:
    name = "water"

    def __init__(self, sim, level, rho_w, cd, air_drag, K):
        pk, mp = sim.setup.packing, sim.setup.micro
        self.O = sim.O
        self.runner = sim.runner
        self.n = pk.n
        self.r = mp.radius
        self.V = pk.cell_volume
        self.area = pk.a ** 2
        self.level, self.rho_w, self.cd, self.air = level, rho_w, cd, air_drag
        g = np.asarray(sim.h["newton"].gravity, float)
        self.g = float(np.linalg.norm(g))
        self.up = -g / self.g if self.g > 0 else np.array([0.0, 0.0, 1.0])
        self.K = K
        self.F = np.zeros((self.n, 3))
        self.x_prev = None
        self.t_prev = None
        self.passes, self.wall, self.sent = 0, 0.0, 0

    def forces(self, pos, vel):
        return buoyancy_drag(pos, vel, self.level, self.r, self.V, self.area, self.rho_w, self.g, self.up, self.cd,
                             self.air)

    def step(self):
        t0 = time.perf_counter()
        O = self.O
        pos = self.runner.positions()
        vel = None
        if self.x_prev is not None and O.time > self.t_prev:
            vel = (pos - self.x_prev) / (O.time - self.t_prev)
        self.x_prev, self.t_prev = pos, O.time
        F, f = self.forces(pos, vel)
        tol = 1e-9 * self.rho_w * self.g * self.V
        changed = np.nonzero(np.abs(F - self.F).max(axis=1) > tol)[0]
        self._send(changed, F)
        self.F[changed] = F[changed]
        self.sent += len(changed)
        self.submerged = float((f * self.V).sum())
        self.passes += 1
        self.wall += time.perf_counter() - t0

    def state(self):
        return {"F": self.F.tolist(), "x_prev": None if self.x_prev is None else self.x_prev.tolist(),
                "t_prev": self.t_prev, "passes": self.passes, "sent": self.sent}

    def set_state(self, s):
        self.F = np.array(s["F"])
        self.x_prev = None if s["x_prev"] is None else np.array(s["x_prev"])
        self.t_prev, self.passes, self.sent = s["t_prev"], s["passes"], s["sent"]
        self._send(np.nonzero(np.abs(self.F).sum(axis=1) > 0)[0], self.F)

    def _send(self, idx, F):
        """Hand the rows ``idx`` of ``F`` [N] to YADE as the particles' permanent forces."""
        setf = self.O.forces.setPermF
        for i, Fi in zip(idx.tolist(), vector_rows(F[idx])):
            setf(i, Fi)

    def report(self):
        return {"level_m": self.level, "rho_w": self.rho_w, "drag_cd": self.cd, "air_drag": self.air,
                "K": self.K, "passes": self.passes, "wall_per_pass_s": self.wall / max(1, self.passes),
                "forces_sent": self.sent}


def engine(sim):
    """The water engine of the scene's water parameters: a PyRunner every ``water_period`` steps,
    to be placed after the integrator (its permanent forces act from the next step on)."""
    v = sim.vals
    w = Water(sim, v["water_level"], v["rho_w"], v["drag_cd"], v["air_drag"], v["water_period"])
    runner = sim.py_engine(w)
    if not sim.resumed:
        # buoyancy acts from the first step: the PyRunner runs after the integrator,
        # so its first pass would leave the first step without it (a restart
        # re-applies the saved forces instead)
        w.step()
    # buoyancy can release at most rho_w g V over the domain height (energy bound of the guard)
    sim.runner.energy_sources.append(lambda: 2.0 * v["rho_w"] * w.g * w.V * w.n * sim.runner.domain_extent)
    sim.runner.measures.append(lambda: {"submerged_volume": getattr(w, "submerged", 0.0)})
    sim.runner.info["water"] = w.report()
    return runner
