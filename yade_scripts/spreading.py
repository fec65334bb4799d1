"""The paper's Fig. 4 particle run: a 30 m x 30 m block spreading under its own
weight on a frictionless bed, with creep on.

The simulated ice is softer than real ice by A / A_phys, so simulated time maps
to physical time as t_phys = t_sim A / A_phys.  Snapshots are taken at the
physical times ``out_years`` (default 0, 3, 5, 7 years); summary.json gives the
block height and base width at those times, and analysis/spreading_compare.py
compares the outlines with the full-Stokes FEM (make fig4).

The creep settings are the ones every block of make spreading-shapes uses; none
was tuned on a spreading benchmark:

* ``melt_energy=deviatoric``: a pressure melts no bond, as Glen's law says
  (a confined Glen block, tests/test_creep_pressure.py);
* ``relax_volume=linear``: the small-strain volume rule, with no step bound;
* ``relax_flip=0.05``: Delaunay flips re-triangulate the spreading lattice (the
  30 m block's height at 6.4 yr is the same at 0.005, 0.01 and 0.05 rad);
* ``E=1e8``, with ``A`` = 2.4e-19 (1e9 Pa / E)^0.5 Pa^-3 s^-1: the run's step count
  grows as E at a fixed creep/elastic time ratio, and at that ratio this scheme
  gives the block the same outline at E = 1e8 and 1e9 (tests/test_spreading_shapes.py);
* ``local_damping=0.3``, near the Glen calibration's derived 0.27: the Glen rate is
  the same at D = 0.27 and 0.72 at a creep/elastic time of 350 (docs/notebook.md),
  and this block's derived 0.214 moves its heights by at most 0.4 points (make
  fig4-variants);
* ``eps_c=0.05`` (no fracture: a creep benchmark), ``relax_break_stretch=0`` and
  a = 1.5 m (20 particles across; the 7-year run takes about 5 min on one core; a = 3,
  2 and 1 m in make fig4-variants: the outline's error against the FEM at 7 yr falls from 8.7 % of the
  block's area at 3 m to 6.2, 5.5 and 5.2 % at 2, 1.5 and 1 m).
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.model.constants import SECONDS_PER_YEAR  # noqa: E402
from engines.run import params, scene  # noqa: E402
from engines.yade import creep, dashpot  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + params.CREEP
                      + ["relax_volume", "relax_break_stretch", "relax_flip", "out_years"],
                      Lx=30.0, Lz=30.0, Ly=10.0, floor="frictionless", E=1e8, A=7.59e-19, t_end=698.6,
                      damp_gravity=True, a=1.5, eps_c=0.05, melt_period=500, melt_lambda_dt=0.05, refreeze_rate=1.0,
                      melt_energy="deviatoric", relax_volume="linear", relax_break_stretch=0.0, relax_flip=0.05,
                      local_damping=0.3)


def sim_time(v, years):
    return years * SECONDS_PER_YEAR * v["A_phys"] / v["A"]


def build(sim):
    v = sim.vals
    # snapshots at the physical output times (the runner takes simulated seconds)
    v["snapshots"] = [sim_time(v, y) for y in v["out_years"] if sim_time(v, y) <= v["t_end"] * (1 + 1e-9)]


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
        creep.engine(sim),       # PyRunner every melt_period steps: melting and refreezing (Glen creep)
    ]


def summarize(sim):
    import pandas as pd
    r, v, pk = sim.runner, sim.vals, sim.setup.packing
    idx = pd.read_csv(os.path.join(r.out, "snapshots", "snapshots.csv"))
    half = 0.5 * pk.size[2] / len(np.unique(np.round(pk.pos[:, 2] / (0.25 * pk.a))))
    rows = []
    for _, row in idx.iterrows():
        p = pd.read_csv(os.path.join(r.out, "snapshots", row["particles"]))
        z0 = p["z"].min()
        base = p[p["z"] < z0 + 0.5 * pk.a]
        rows.append({"t_sim_s": float(row["t"]), "t_phys_years": float(row["t"]) * v["A"] / v["A_phys"] / SECONDS_PER_YEAR,
                     "height_m": float(p["z"].max() + half - (z0 - half)),
                     "base_width_m": float(base["x"].max() - base["x"].min() + pk.a)})
    r.summary.update(outline_stats=rows, A_sim=v["A"], A_phys=v["A_phys"])


if __name__ == "__main__":
    scene.main("spreading", TABLE, engines, build=build, summarize=summarize)
