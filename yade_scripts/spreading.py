"""The paper's Fig. 4 particle run: a 30 m x 30 m block spreading under its own
weight on a frictionless bed, with creep on.

The simulated ice is softer than real ice by A / A_phys (the paper: about 1e5), so
simulated time maps to physical time as t_phys = t_sim A / A_phys.  Snapshots are
taken at the physical times ``out_years`` (default 0, 3, 5, 7 years) for the
comparison with the full-Stokes solution (analysis/stokes_spreading.py).
summary.json gives the block height and base width at those times;
analysis/spreading_compare.py compares the outlines with the full-Stokes FEM (make fig4).

Scene-level choices for the large (order-1) strain of 7 years (measured on the a = 3 m block,
110 particles; the numbers are in the README):

* ``relax_volume=area``: each particle keeps its bonded-triangle area.  The default linear
  trace removal keeps the sum of bond stretches, which at finite strain compacts the lower
  third of the block by 25 % by 3 yr (height -10.6 %, occupied area -7 %).
* ``eps_c=0.05``: no fracture (a creep benchmark).  A fractured relax-mode bond repels with its
  accumulated rest offset: with eps_c = 3e-4 (a = 2 m) a cascade broke 95 % of the bonds at 1.6 yr.
* ``local_damping=0.3``: damps the vibrations the melt events inject (at the derived 0.07 the
  kinetic energy was about 10x higher and the 3-yr base 6.6 % wider).
* ``relax_flip=0.05``: neighbour exchange by Delaunay flips (engines/creep.py, Creep.flip): a
  bond whose two triangles' opposite angles sum to more than pi + 0.05 rad is replaced by the
  other diagonal of their quadrilateral, so the lattice re-triangulates as it spreads and keeps
  its bond count (289).  With flips, one melt changes a rest length by at most 5e-5 for the area
  (AREA_STEP_MAX = 5e-5, calibrated on this benchmark); without a bound the flips rang the lattice
  and the runs were stopped as unstable at 4.0-4.8 yr, and at 2e-4 the block slumped after 5 yr.  ``relax_break_stretch=0`` (no bond breaks for length): the old
  exchange (a melted bond beyond 1.35 a breaks) completed 7 yr but lost bonds (289 -> 205)
  and slumped into a pile by 5 yr (height -22.6 %, area error 68 %; README: Fig. 4).
* a = 3 m: the 7-year run takes about 8 min on one core.
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines import params, scene  # noqa: E402
from engines.creep import SECONDS_PER_YEAR  # noqa: E402

TABLE = params.select(scene.RUN + scene.BLOCK + scene.ICE + scene.ENV + scene.CREEP
                      + ["relax_volume", "relax_break_stretch", "relax_flip", "out_years"],
                      Lx=30.0, Lz=30.0, Ly=10.0, floor="frictionless", A=2.4e-19, t_end=2209.0,
                      damp_gravity=True, a=3.0, eps_c=0.05, melt_period=15, refreeze_rate=1.0,
                      relax_volume="area", relax_break_stretch=0.0, relax_flip=0.05, local_damping=0.3)


def sim_time(v, years):
    return years * SECONDS_PER_YEAR * v["A_phys"] / v["A"]


def compose(sim):
    v = sim.vals
    # snapshots at the physical output times (the runner takes simulated seconds)
    v["snapshots"] = [sim_time(v, y) for y in v["out_years"] if sim_time(v, y) <= v["t_end"] * (1 + 1e-9)]
    scene.add_creep(sim)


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
    scene.main("spreading", TABLE, compose=compose, summarize=summarize)
