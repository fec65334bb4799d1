"""Free longitudinal vibration of a bonded block (no floor, no gravity, no damping
by default): the energy-conservation check of the integrator and the bond law.

The block starts undeformed with the velocity of its fundamental free-free mode,
v_x = v0 cos(pi (x - x_min) / L); total energy Ekin + Eel is then conserved by
the undamped dynamics.  YADE's leapfrog stores velocities half a step behind
positions, so Ekin + Eel read at one instant oscillates by about omega*dt/2 of the
total at twice the mode frequency; the drift is therefore the change of the
total averaged over the first and the last tenth of the run (many periods).
"""
import math
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.run import params, scene  # noqa: E402
from engines.yade import dashpot  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + ["v0"],
                      Lx=20.0, Lz=6.0, Ly=4.0, floor="none", g=0.0, t_end=2.0, local_damping=0.0,
                      contact_damping=0.0)


def build(sim):
    pk, O, v0 = sim.setup.packing, sim.O, sim.vals["v0"]
    x = pk.pos[:, 0]
    L = x.max() - x.min()
    for i, xi in enumerate(x):
        O.bodies[i].state.vel = (v0 * math.cos(math.pi * (xi - x.min()) / L), 0, 0)


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
    ]


def summarize(sim):
    import pandas as pd
    ts = pd.read_csv(os.path.join(sim.runner.out, "timeseries.csv"))
    e = (ts["Ekin"] + ts["Eel"] + ts["Epot"]).to_numpy()
    t = ts["t"].to_numpy()
    early, late = t <= 0.1 * t[-1], t >= 0.9 * t[-1]
    e0, e1 = e[early].mean(), e[late].mean()
    sim.runner.summary.update(E_start_J=e0, E_end_J=e1, rel_drift=float((e1 - e0) / e0),
                              max_rel_oscillation=float(np.max(np.abs(e - e0)) / e0),
                              steps=int(ts["step"].iloc[-1]),
                              Eel_max_J=float(ts["Eel"].max()), Ekin_min_J=float(ts["Ekin"].min()))


if __name__ == "__main__":
    scene.main("vibration", TABLE, engines, build=build, summarize=summarize)
