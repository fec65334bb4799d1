"""A general ice block: bonded particles on a floor under (optionally tilted) gravity.

Run:  /usr/bin/python3 yade_scripts/block.py key=value ...
      yade -n -x yade_scripts/block.py key=value ...
      yade-batch data/block.table yade_scripts/block.py
Parameters: docs/parameters.md (engines/run/params.py holds each definition).
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.run import params, scene  # noqa: E402
from engines.yade import creep, dashpot, water  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + ["creep"] + params.CREEP +
                      ["water"] + params.WATER, Lx=10.0, Lz=10.0, t_end=1.0)


def build(sim):
    if sim.vals["water"]:
        # the represented bottom face: mean height of the initial bottom layer minus half a layer
        # spacing (robust to the small tilt a floating block may rock with)
        pk = sim.setup.packing
        z0 = pk.pos[:, 2]
        layer = np.where(z0 < z0.min() + 0.25 * pk.a)[0]
        half = 0.5 * pk.size[2] / len(np.unique(np.round(z0 / (0.25 * pk.a))))
        sim.runner.measures.append(lambda: {"bottom": float(sim.runner.positions()[layer, 2].mean() - half)})


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
        creep.engine(sim) if sim.vals["creep"] else None,   # PyRunner every melt_period steps: Glen creep
        water.engine(sim) if sim.vals["water"] else None,   # PyRunner every water_period steps: buoyancy, drag
    ]


def summarize(sim):
    last = sim.runner.last_row
    sim.runner.summary.update(final_Ekin_J=last["Ekin"], bonds_final=last["bonds"],
                              bonds_initial=sim.runner.info["bonds_initial"], fragments_final=last["fragments"],
                              contacts_final=last["contacts"])
    if "water" in sim.engines:
        import os
        import pandas as pd
        ts = pd.read_csv(os.path.join(sim.runner.out, "timeseries.csv"))
        late = ts["t"] >= 0.75 * ts["t"].iloc[-1]
        H = sim.setup.packing.size[2]
        draft = sim.vals["water_level"] - ts["bottom"][late].mean()
        sim.runner.summary.update(draft_last_quarter_m=float(draft), block_height_m=H,
                                  draft_fraction=float(draft / H),
                                  archimedes_fraction=sim.vals["rho"] / sim.vals["rho_w"])


if __name__ == "__main__":
    scene.main("block", TABLE, engines, build=build, summarize=summarize)
