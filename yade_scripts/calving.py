"""The paper's Fig. 2: a 30 m x 30 m ice block in 20 m of water on a muddy sea floor.

The block stands on a soft floor (linear normal and tangential springs, high
friction: the "muddy sea floor" that stops it sinking and, once stuck, sliding)
in still water (buoyancy from each particle's submerged cap, quadratic drag).
It is unstable from t = 0: cracks open near the waterline and it calves.
Fragments are the connected components of the intact-bond graph; summary.json
gives the calving duration and the fragment-size fits of the paper's Eq. 2 early
in the event and at the end.

Choices the paper does not state (each a parameter): ice 1000 kg/m^3 as in the
paper and sea water 1028 kg/m^3 (the paper gives none); eps_c = 5e-5, half the
low end of the paper's (1-5)e-4, with a bond shear strength of 0.35 times the
tensile one: the weakest change from the paper's values under which this
lattice calves at all (measured, report/calving_regimes.md: at the paper's C'
the block stands intact from eps_c = 6e-5 up, and from 1e-4 up at every damping
and shear strength that does not grind it to single particles); a cryostatic
initial stress (prestress=cryostatic: ice that has crept to a terminus carries
-rho g depth, buoyancy taken off under water; a stress-free lattice loaded by
gravity at t = 0 is the other choice, prestress=none); a 1 % bond porosity so
seeds differ; collision damping from the paper's C' as YADE local damping
acting on the net force including gravity (damp_gravity=1: with gravity
excluded, local damping would hold a floating body anywhere within +-D of its
weight); mud springs 1e8 N/m normal, 1e7 N/m tangential per contact with
friction 1.0.

What it does (measured, three seeds, README "Known limits"): cracks open along
the lattice's 60-degree planes from the first step, both flanks collapse into
the water within 2-3 s and spread as debris, and a triangular core of about half
the block stays grounded.  The debris is mostly single particles: the free
Eq. 2 exponent is 2.7-3.3 (+-0.2) at 2 s and 4.6-5.3 (+-0.3) at 40 s, not the
paper's 1.5.
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines import params, scene  # noqa: E402

TABLE = params.select(scene.RUN + scene.BLOCK + scene.ICE + scene.ENV + scene.WATER + ["early_time"],
                      Lx=30.0, Lz=30.0, Ly=10.0, t_end=40.0, floor="soft", floor_friction=1.0, porosity=0.01,
                      damp_gravity=True, rho=1000.0, eps_c=5e-5, shear_strength_ratio=0.35,
                      prestress="cryostatic", water_level=20.0,
                      snapshots=[0.0, 1.0, 2.0, 5.0, 10.0, 20.0])


def compose(sim):
    scene.add_water(sim)
    scene.add_dashpot(sim)


def summarize(sim):
    import pandas as pd
    from analysis import fragments, powerlaw_fit
    r, v = sim.runner, sim.vals
    ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
    b0 = r.info["bonds_initial"]
    broken = b0 - ts["bonds"].to_numpy()
    t = ts["t"].to_numpy()
    s = r.summary
    if broken[-1] > 0:
        t_first = float(t[np.argmax(broken > 0)])
        t90 = float(t[np.argmax(broken >= 0.9 * broken[-1])])
        s.update(first_fracture_s=t_first, calving_duration_s=t90 - t_first, bonds_broken=int(broken[-1]))
    idx = pd.read_csv(os.path.join(r.out, "snapshots", "snapshots.csv"))
    D = sim.setup.packing.dim
    tau = powerlaw_fit.theory_exponent(D)
    spectra = {}
    for label, target in (("early", v["early_time"]), ("late", float(idx["t"].iloc[-1]))):
        k = int(np.argmin(np.abs(idx["t"] - target)))
        row = idx.iloc[k]
        fr = fragments.fragments_from_snapshot(os.path.join(r.out, "snapshots", row["particles"]),
                                               os.path.join(r.out, "snapshots", row["bonds"]))
        sizes = fr.counts
        out = {"t": float(row["t"]), "fragments": int(len(sizes)), "largest": int(sizes.max()),
               "sizes": sorted(int(x) for x in sizes)}
        for name, kw in (("fixed", {"tau": tau}), ("free", {})):
            try:
                f = powerlaw_fit.fit_eq2(sizes, **kw)
                out[name] = {"tau": f.tau, "tau_err": f.tau_err, "s0": f.s0, "s0_err": f.s0_err, "n": f.n}
            except (ValueError, RuntimeError, FloatingPointError) as e:
                out[name] = {"error": str(e)}
        spectra[label] = out
    pos = r.positions()
    s.update(theory_exponent=tau, spectra=spectra, total_mass_kg=float(r.mass.sum()),
             mass_initial_kg=r.info["total_mass_kg"], front_advance_m=float(pos[:, 0].max()
                                                                             - sim.setup.packing.pos[:, 0].max()))


if __name__ == "__main__":
    scene.main("calving", TABLE, compose=compose, summarize=summarize)
