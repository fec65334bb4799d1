"""The paper's Fig. 2: a 30 m x 30 m ice block in 20 m of water on a muddy sea floor.

The block stands on a soft floor (linear normal and tangential springs, high
friction: the "muddy sea floor") in still water (buoyancy from each particle's
submerged cap, quadratic drag), stress-free at t = 0 with fracture live from the
first step (the paper's start).  Fragments are the connected components of the
intact-bond graph; summary.json gives the first fracture, the calving duration and the
fragment-size fits of the paper's Eq. 2 (to every piece from s = 1, and by the fit convention
of analysis/powerlaw_fit.fit_spectrum: s >= 2 without the largest) early in the event
(``early_time``) and at the end.

The model is issue 16's, chosen from the measurements in docs/notebook.md: HiDEM's fracture rule
(``fracture_rule=hidem``: a bond breaks when its stretch plus 0.05 m times its bending angle exceeds
eps_c a, with no shear term; engines/yade/bending_fracture.py), the paper's C' = 1e5 N s/m as Eq. 1's
dashpot on the whole relative velocity of touching pairs (``dashpot=1 dashpot_mode=full``, no local
damping; engines/yade/dashpot.py), and HiDEM's porosity 0.1 (a tenth of the bonds broken at start) with
E = 1.35e9 Pa, which leaves the porous assembly the paper's modulus of 1e9 Pa (1.01e9: 0.748 of the intact
lattice's: data/porosity_modulus.json; the manifest's E_assembly_Pa).  eps_c = 1.5e-4, inside the paper's
(1-5)e-4.  The other choices the paper does not state are parameters with their defaults below (ice
1000 kg/m^3 as in the paper, sea water 1028 kg/m^3, mud springs 1e8 / 1e7 N/m, friction 1.0); the
measurements behind them: docs/scene_choices.md.  ``fracture_start`` > 0 gives the settled start: the
bonds cannot break before that time; the default 0 is the paper's start.  ``fracture_rule=yade``
breaks bonds by YADE's tension-or-shear law instead (``shear_strength_ratio``; the only rule in 3D).

Changes to the paper's geometry (issue 16; the defaults leave the block as the paper
draws it, and it does not calve: README "Known limits"): ``notch_depth`` x ``notch_height`` cuts a
waterline notch into the front (+x) face before bonding (melt undercut, engines/model/front.py);
``bed_drop_x`` ends the floor that far behind the front face and continues it ``bed_drop_depth`` lower
(engines/yade/bed_drop.py; Figs. 2 and 3A: a 60 m block over a 15 m overhang, data/calving.table);
``crevasse_x`` cuts the bonds across a vertical surface crevasse that far behind the front,
``crevasse_depth`` deep (engines/model/front.py).
"""
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.run import params, scene  # noqa: E402
from engines.run.params import ParamError  # noqa: E402
from engines.yade import bed_drop, bending_fracture, contacts, dashpot, fracture_start, water  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + params.WATER
                      + ["early_time", "fracture_start", "notch_depth", "notch_height", "bed_drop_x",
                         "bed_drop_depth", "crevasse_x", "crevasse_depth", "contact_stiffness", "fracture_rule", "bend_arm"],
                      Lx=30.0, Lz=30.0, Ly=10.0, t_end=40.0, floor="soft", floor_friction=1.0, porosity=0.1,
                      E=1.35e9, rho=1000.0, eps_c=1.5e-4, fracture_rule="hidem", dashpot=True,
                      dashpot_mode="full", local_damping=0.0, shear_strength_ratio=0.35,
                      prestress="none", water_level=20.0,
                      snapshots=[0.0, 1.0, 2.0, 5.0, 10.0, 20.0])


def check(vals):
    """The notch and the bed drop must leave ice behind them and something to stand on."""
    if vals["notch_depth"] >= vals["Lx"]:
        raise ParamError("notch_depth", f"must be below the block length Lx = {vals['Lx']:g} m")
    if vals["bed_drop_x"] >= vals["Lx"]:
        raise ParamError("bed_drop_x", f"must be below the block length Lx = {vals['Lx']:g} m")
    if vals["crevasse_x"] >= vals["Lx"]:
        raise ParamError("crevasse_x", f"must be below the block length Lx = {vals['Lx']:g} m")
    if vals["crevasse_x"] > 0 and vals["crevasse_depth"] >= vals["Lz"]:
        raise ParamError("crevasse_depth", f"must be below the block height Lz = {vals['Lz']:g} m (a deeper cut "
                         "splits the block)")
    if vals["bed_drop_x"] > 0 and vals["floor"] == "none":
        raise ParamError("bed_drop_x", "needs a floor (floor=none has none to drop)")
    if vals["fracture_rule"] == "hidem" and vals["dim"] != 2:
        raise ParamError("fracture_rule", "hidem reads the particles' rotations about y: 2D scenes only (dim=2)")


def build(sim):
    """After the block is built and bonded: the stepped floor (bed_drop_x > 0), softer contacts
    (contact_stiffness < 1)."""
    bed_drop.install(sim)
    contacts.install(sim)


def engines(sim):
    """YADE's engine list, in the order it runs every step."""
    b = sim.block                # the block's engines (engines/yade/block.py)
    return [
        b.resetter,              # ForceResetter
        b.collider,              # InsertionSortCollider: spheres and floor boxes
        fracture_start.engine(sim),  # PyRunner: bonds unbreakable until fracture_start (None when it is 0 or under hidem)
        bending_fracture.engine(sim),  # PyRunner: HiDEM's stretch-plus-bending rule (None unless fracture_rule=hidem)
        b.interactions,          # InteractionLoop: cohesive-frictional beams, contacts
        dashpot.engine(sim),     # PyRunner: C' on relative velocities (None unless dashpot=1), before the integrator
        b.newton,                # NewtonIntegrator: leapfrog, gravity, local damping
        water.engine(sim),       # PyRunner every water_period steps: buoyancy and drag
    ]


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
    if v["fracture_start"] > 0:
        s["fracture_start_s"] = v["fracture_start"]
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
        for name, kw in (("fixed", {"tau": tau}), ("free", {})):      # every piece, from s = 1
            try:
                f = powerlaw_fit.fit_eq2(sizes, **kw)
                out[name] = {"tau": f.tau, "tau_err": f.tau_err, "s0": f.s0, "s0_err": f.s0_err, "n": f.n}
            except (ValueError, RuntimeError, FloatingPointError) as e:
                out[name] = {"error": str(e)}
        c = powerlaw_fit.fit_spectrum(sizes, tau)     # the fit convention: s >= 2 without the largest
        out["convention"] = {"s_min": c.s_min, "n": c.n, "decades": c.decades, "singles_frac": c.singles_frac,
                             "largest_frac": c.largest_frac, "lr_p": c.lr_p, "error": c.error,
                             **({"tau": c.free.tau, "tau_err": c.free.tau_err, "s0": c.free.s0} if c.free else {})}
        spectra[label] = out
    pos = r.positions()
    s.update(theory_exponent=tau, spectra=spectra, total_mass_kg=float(r.mass.sum()),
             mass_initial_kg=r.info["total_mass_kg"], front_advance_m=float(pos[:, 0].max()
                                                                             - sim.setup.packing.pos[:, 0].max()))


if __name__ == "__main__":
    scene.main("calving", TABLE, engines, build=build, summarize=summarize, check=check)
