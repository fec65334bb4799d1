"""Creep test: a bonded block in uniaxial compression under constant stress.

The top particles carry a constant downward force (stress x top area); the block
stands on a frictionless floor and its sides are free, so the stress in the block
is uniaxial.  Melting and refreezing let it flow; the strain rates of the middle
of the block (least-squares slopes of the displacement field) over the second
half of the run give Glen's effective strain rate and, with the effective stress,
the measured rate factor:

  2D (in-plane): tau_e = sigma/2,       eps_e = |eps_zz - eps_xx| / 2
  3D:            tau_e = sigma/sqrt(3), eps_e = |eps_zz - (eps_xx+eps_yy)/2| / sqrt(3)
  A_measured = eps_e_dot / tau_e^3.

Uniaxial compression rather than simple shear: it needs no periodic boundary or
shear grips, and the frictionless floor leaves the stress uniform.
"""
import math
import os
import sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy: the eigensolver for dt must not depend on the caller's threads

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.model import strain  # noqa: E402
from engines.run import params, scene  # noqa: E402
from engines.yade import creep, dashpot, loading  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV + params.CREEP + ["stress", "confining", "mass_scale"]
                      + ["relax_volume", "relax_break_stretch", "relax_flip"],
                      Lx=16.0, Lz=16.0, Ly=8.0, floor="frictionless", g=0.0, t_end=20.0, A=2e-20,
                      melt_period=500, melt_lambda_dt=0.05)


def strains(sim):
    pk = sim.setup.packing
    pos = sim.runner.positions()
    u = pos - sim.pos0
    out = {}
    for ax, name in ((0, "eps_xx"), (2, "eps_zz")) + (((1, "eps_yy"),) if pk.dim == 3 else ()):
        m = sim.core
        out[name] = strain.slope(sim.pos0[:, ax], u[:, ax], m)
    return out


def build(sim):
    v, O, pk = sim.vals, sim.O, sim.setup.packing
    sim.pos0 = pk.pos.copy()
    z = pk.pos[:, 2]
    top = np.where(z > z.max() - 0.25 * pk.a)[0]
    area = pk.size[0] * pk.size[1]
    p = v["confining"]
    sim.runner.open_work = True     # the loads do work (the guard's energy accounting is open)
    load = (v["stress"] + p) * area      # the dead loads' total magnitude [N]
    loading.set_perm_force(O, top, (0, 0, -load))
    if p > 0:   # the side faces: the end particles of every row (two columns deep, rows staggered)
        for ax in range(2 if pk.dim == 3 else 1):
            side = pk.size[2] * pk.size[1 - ax]
            for sign, ids in ((1, strain.face(pk.pos[:, [ax]], pk.a, "left")),
                              (-1, strain.face(pk.pos[:, [ax]], pk.a, "right"))):
                f = [0.0, 0.0, 0.0]
                f[ax] = sign * p * side
                loading.set_perm_force(O, ids, f)
                load += p * side
    # the most work the dead loads can do while their particles stay in the domain (the guard's bound)
    sim.runner.energy_sources.append(lambda: 2.0 * load * sim.runner.domain_extent)
    # the middle of the block, away from the loaded top and the floor
    lo, hi = pk.pos.min(0), pk.pos.max(0)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    core = np.ones(pk.n, bool)
    for ax in range(3 if pk.dim == 3 else 1):
        core &= np.abs(pk.pos[:, ax] - c[ax]) <= 0.6 * h[ax] + 1e-9
    core &= np.abs(z - c[2]) <= 0.6 * h[2] + 1e-9
    sim.core = core
    sim.top, sim.area = top, area
    sim.runner.measures.append(lambda: strains(sim))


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


def steady_rate(t, e, blocks=5):
    """Slope of e(t) over the second half, and its standard error from the scatter of
    the slopes of `blocks` consecutive sub-intervals."""
    m = t >= t[0] + 0.5 * (t[-1] - t[0])
    t, e = t[m], e[m]
    slope = np.polyfit(t, e, 1)[0]
    parts = [np.polyfit(tt, ee, 1)[0] for tt, ee in zip(np.array_split(t, blocks), np.array_split(e, blocks))
             if len(tt) > 2]
    err = float(np.std(parts, ddof=1) / math.sqrt(len(parts))) if len(parts) > 1 else float("nan")
    return float(slope), err


def summarize(sim):
    import pandas as pd
    v, pk, r = sim.vals, sim.setup.packing, sim.runner
    ts = pd.read_csv(os.path.join(r.out, "timeseries.csv"))
    t = ts["t"].to_numpy()
    rates = {k: steady_rate(t, ts[k].to_numpy()) for k in ("eps_xx", "eps_zz", "eps_yy") if k in ts}
    s = v["stress"]
    if pk.dim == 2:
        tau = s / 2.0
        d = rates["eps_zz"][0] - rates["eps_xx"][0]
        derr = math.hypot(rates["eps_zz"][1], rates["eps_xx"][1])
        ee, eerr = abs(d) / 2.0, derr / 2.0
    else:
        tau = s / math.sqrt(3.0)
        lat = 0.5 * (rates["eps_xx"][0] + rates["eps_yy"][0])
        d = rates["eps_zz"][0] - lat
        derr = math.hypot(rates["eps_zz"][1], 0.5 * math.hypot(rates["eps_xx"][1], rates["eps_yy"][1]))
        ee, eerr = abs(d) / math.sqrt(3.0), derr / math.sqrt(3.0)
    cr = sim.engines["creep"]
    b = ts["bonds"].to_numpy()
    half = t >= 0.5 * t[-1]
    r.summary.update(stress_Pa=s, confining_Pa=v["confining"], tau_e_Pa=tau, strain_rates={k: {"rate_per_s": a, "err": e} for k, (a, e) in
                                                                 rates.items()},
                     eps_e_rate_per_s=ee, eps_e_rate_err=eerr, A_measured=ee / tau ** 3,
                     A_measured_err=eerr / tau ** 3, A_requested=v["A"], A_raw=cr.A_raw,
                     c_measured=(ee / tau ** 3) / cr.A_raw, A_rel_error=(ee / tau ** 3) / v["A"] - 1.0,
                     strain_final=float(ts["eps_zz"].iloc[-1]), elastic_strain=s / v["E"],
                     bonds_mean_second_half=float(b[half].mean()), bonds_std_second_half=float(b[half].std()),
                     bonds_initial=r.info["bonds_initial"], melted=cr.melted, refrozen=cr.refrozen,
                     creep_pass_wall_s=cr.wall / max(1, cr.passes), creep_passes=cr.passes, max_lambda_dt=cr.max_lam_dt, t_phys_end_s=float(ts["t_phys"].iloc[-1]))


if __name__ == "__main__":
    scene.main("glen_creep", TABLE, engines, build=build, summarize=summarize)
