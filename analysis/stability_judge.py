"""Stability judgement of a finished run (no YADE; yade_scripts/studies/stability.py runs the matrix).

Independent judgement of a finished run folder (not the run guard's; ``assess``,
``judge``), from quantities fixed before the run starts, so a run that blows up
cannot raise its own bound:

* finite numbers in every output file;
* at every snapshot (the stability matrix takes them at 0, 1/4, 1/2 and 3/4 of
  t_end and at the end) every particle centre inside the judged box (``judge_box``): the cube
  of half-width B = 10 L + 100 m about the origin, L the largest block size, and
  with a floor (``floor`` not ``none``) z at or above the lowest particle bottom
  at t = 0, the floor's top;
* overlaps below half a radius at every record;
* the largest kinetic energy of the whole timeseries at most (1 + MARGIN) times
  the energy budget (``energy_budget``)

      budget = sum_i [U_i(p_i0) - min over the box of U_i]      gravity, buoyancy
             + Ekin(0) + Eel(0)                                 t = 0 record
             + N_b F_p^2 / (2 kn)                                cryostatic prestress
             + F_ob (B - min_i x_i0)                             slope overburden

  with U_i = -m_i g.p (g = engines/model/ice.gravity_vector(g, tilt), g and tilt from
  the manifest), plus,
  with water, the buoyancy potential rho_w g V_i int_z^(level + r) f(z') dz'
  (f the submerged fraction of engines/yade/water.py, V_i = m_i / rho), minimised
  per particle over the box (at most m_i g (z_i0 - z_lo) + rho_w g V_i
  (level + r_i - z_lo)).  Ekin(0) is the larger of the t = 0 record and the t = 0
  snapshot's velocities (yade_scripts/vibration.py starts in a velocity mode); the prestress
  is set after the t = 0 record, so its energy is bounded separately by every
  initial bond N_b at the largest prestress bond force F_p; F_ob is the total
  overburden force (along +x) from the manifest.  Local damping, the dashpot,
  drag and fracture only remove energy.

MARGIN = 0.1 covers the integration error: YADE's leapfrog reads velocities half
a step behind positions, so an undamped free vibration (yade_scripts/vibration.py, 6 m block,
no dashpot, 0.5 s) reaches max Ekin / budget = 1.000 at dt = 0.3 x the guard's
limit and 1.013 at dt = the limit; every stable case of the matrix stays at or
below 1.000 (the vibration cases at t = 0; the largest after t = 0 is 0.985),
the gravity cases below 0.17.  The blown-up runs reach 1.32 (3D block at 1.5 x
the limit, before the guard bounded runs without open external work by this same budget,
engines/run/guard.py available_energy; it is stopped now) to 3e10, and the undamped
vibration at 1.1 x the limit 2e3.
"""
import json
import math
import os

import numpy as np
import pandas as pd

from engines.model.ice import gravity_vector
from engines.run import params as P

MARGIN = 0.1     # relative allowance for integration error on the energy budget (module docstring)


def _value(params, name, default=None):
    """A parameter value from a manifest's ``parameters`` (``{name: {"value": v}}``) or a plain dict."""
    v = params.get(name, default)
    return v.get("value", default) if isinstance(v, dict) else v


def has_water(params):
    """Water as the run decided it (engines.run.params.has_water), from a manifest's parameters."""
    return P.has_water({k: _value(params, k) for k in params})


def judge_box(pos, radius, params, L):
    """(lo, hi): the region the judge lets particle centres reach [m].

    The cube of half-width 10 L + 100 m about the origin (L the largest block
    size); with a floor (``floor`` not ``none``) z is bounded below by the
    lowest particle bottom at t = 0 (the floor's top, engines/yade/block.py)."""
    pos, radius = np.asarray(pos, float), np.asarray(radius, float)
    B = 10.0 * float(L) + 100.0
    lo, hi = np.full(3, -B), np.full(3, B)
    if _value(params, "floor", "none") != "none":
        lo[2] = float((pos[:, 2] - radius).min())
    return lo, hi


def _buoyancy_potential(z, r, level):
    """Potential of the buoyancy force rho_w g V f(z) per unit rho_w g V [m]: the
    integral of the submerged fraction f (engines/yade/water.py) from z up to where it
    vanishes, level + r; level - z once the particle is under."""
    h = np.clip(level - (z - r), 0.0, 2.0 * r)
    return h ** 3 / (4.0 * r ** 2) - h ** 4 / (16.0 * r ** 3) + np.maximum(0.0, level - r - z)


def energy_budget(pos, mass, radius, params, lo, hi, ekin0=0.0, eel0=0.0, load_N=0.0, vel0=None, prestress_J=0.0):
    """The most kinetic energy a run can reach without creating energy [J], from the
    state at t = 0 alone.  Returns a dict of the terms and their ``total``.

    pos (n, 3), mass (n,), radius (n,): the particles at t = 0; params: the run's
    parameters (g, tilt, water, water_level, rho_w, rho; plain or manifest form);
    lo, hi: the region particle centres may reach (judge_box); ekin0, eel0: the
    kinetic and elastic (bond, contact) energy of the t = 0 record; load_N: a
    constant force along +x on the block (the slope's overburden), total [N];
    vel0 (n, 3): initial velocities (the kinetic term is the larger of ekin0 and
    their translational energy); prestress_J: the energy the cryostatic prestress
    puts into the bonds (set after the t = 0 record, so not in its Eel).

    * potential: sum over particles of U_i(p_i0) - min U_i over [lo, hi], U_i the
      potential of gravity (engines/model/ice.gravity_vector) and, with water, of
      buoyancy rho_w g V_i f(z) upwards (V_i = m_i / rho, the volume the mass
      stands for, as engines/yade/water.py uses): U_i = m_i g z + rho_w g V_i
      int_z^(level+r) f.  U_i is convex in z, so its minimum is at the bound or
      where f = rho / rho_w.  This is at most m_i g (z_i0 - z_lo) plus
      rho_w g V_i (level + r_i - z_lo);
    * kinetic0 + elastic0 + prestress: what the run starts with;
    * load: load_N (hi_x - min x_i0), the largest work of a +x force in the box.
    """
    pos, mass, radius = np.asarray(pos, float), np.asarray(mass, float), np.asarray(radius, float)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    g = float(_value(params, "g"))
    tilt = float(_value(params, "tilt", 0.0))
    gv = gravity_vector(g, tilt)
    # -U/m = gv . p is largest at the box corner that gravity points to, per axis
    best = np.maximum(gv * lo, gv * hi)
    pot_axis = mass[:, None] * (best[None, :] - pos * gv[None, :])
    if has_water(params) and g > 0:
        if tilt != 0.0:
            raise ValueError("water needs untilted gravity (tilt=0), as the scenes require")
        level, rho_w = float(_value(params, "water_level")), float(_value(params, "rho_w"))
        V = mass / float(_value(params, "rho"))
        wV = rho_w * V

        def U(z):
            return mass * g * z + wV * g * _buoyancy_potential(z, radius, level)
        # dU/dz = g (m - rho_w V f(z)), f falling from 1 to 0 across [level - r, level + r]
        c = mass / wV
        h_lo, h_hi = np.zeros_like(radius), 2.0 * radius
        for _ in range(80):
            h = 0.5 * (h_lo + h_hi)
            up = h * h * (3.0 * radius - h) / (4.0 * radius ** 3) < c
            h_lo, h_hi = np.where(up, h, h_lo), np.where(up, h_hi, h)
        zstar = np.where(c >= 1.0, lo[2], level + radius - 0.5 * (h_lo + h_hi))
        zstar = np.clip(zstar, lo[2], hi[2])
        pot_axis[:, 2] = U(pos[:, 2]) - U(zstar)
    potential = float(np.maximum(pot_axis, 0.0).sum())
    kin = float(ekin0)
    if vel0 is not None:
        kin = max(kin, float(0.5 * (mass * (np.asarray(vel0, float) ** 2).sum(axis=1)).sum()))
    load = float(load_N) * max(0.0, float(hi[0] - pos[:, 0].min()))
    terms = {"potential": potential, "kinetic0": kin, "elastic0": max(0.0, float(eel0)),
             "prestress": max(0.0, float(prestress_J)), "load": load}
    terms["total"] = sum(terms.values())
    return terms


def _overburden_N(out, m, params):
    """Total overburden force on the upper edge [N] (slope scene), None if unknown."""
    if float(_value(params, "overburden", 0.0) or 0.0) <= 0.0:
        return 0.0
    ob = m.get("info", {}).get("overburden")
    if ob is None:
        s = os.path.join(out, "summary.json")
        if os.path.exists(s):
            with open(s) as f:
                ob = json.load(f).get("overburden")
    return None if ob is None else float(ob["total_applied_N"])


def _prestress_J(m):
    """Bound on the energy of the cryostatic prestress [J]: every initial bond at the
    largest prestress bond force F, F^2 / (2 kn) each (engines/yade/block.prestress shifts
    the bonds' rest overlap after the bonding step, so the t = 0 record's Eel lacks it)."""
    info = m.get("info", {})
    F = info.get("prestress_bond_force_max_N")
    if not F:
        return 0.0
    return info["bonds_initial"] * F * F / (2.0 * info["micro"]["kn"])


def assess(out):
    """Everything the judgement looks at: a dict with ``ok``, ``why`` and, where it
    got that far, ``budget`` (energy_budget's terms) and ``ratio`` (max Ekin over
    the budget's total)."""
    for root, _, files in os.walk(out):
        for fn in files:
            if fn.endswith(".csv"):
                with open(os.path.join(root, fn)) as f:
                    t = f.read().lower()
                if "nan" in t or "inf" in t:
                    return {"ok": False, "why": f"non-finite number in {fn}"}
    ts = pd.read_csv(os.path.join(out, "timeseries.csv"))
    idx = pd.read_csv(os.path.join(out, "snapshots", "snapshots.csv"))
    with open(os.path.join(out, "manifest.json")) as f:
        m = json.load(f)
    params = {k: v["value"] for k, v in m["parameters"].items()}
    first = idx.iloc[0]
    if float(first["t"]) != 0.0 or float(ts["t"].iloc[0]) != 0.0:
        return {"ok": False, "why": "cannot judge: no snapshot or record at t = 0"}
    p0 = pd.read_csv(os.path.join(out, "snapshots", first["particles"]))
    pos0 = p0[["x", "y", "z"]].to_numpy()
    r0 = p0["radius"].to_numpy()
    L = max(m["info"]["block_size_effective_m"])
    lo, hi = judge_box(pos0, r0, params, L)
    load = _overburden_N(out, m, params)
    if load is None:
        return {"ok": False, "why": "cannot judge: overburden without its total force"}
    b = energy_budget(pos0, p0["mass"].to_numpy(), r0, params, lo, hi, ekin0=ts["Ekin"].iloc[0],
                      eel0=ts["Eel"].iloc[0], load_N=load, vel0=p0[["vx", "vy", "vz"]].to_numpy(),
                      prestress_J=_prestress_J(m))
    ek = float(ts["Ekin"].max())
    res = {"budget": b, "ratio": ek / b["total"] if b["total"] > 0 else (0.0 if ek == 0 else math.inf)}
    for name in idx["particles"]:
        x = pd.read_csv(os.path.join(out, "snapshots", name))[["x", "y", "z"]].to_numpy()
        if (x < lo).any() or (x > hi).any():
            return {**res, "ok": False, "why": f"particles outside the judged box in {name}"}
    if ts["max_overlap"].max() > 0.5:
        return {**res, "ok": False, "why": "overlap beyond half a radius"}
    if ek > (1.0 + MARGIN) * b["total"]:
        return {**res, "ok": False, "why": f"kinetic energy {res['ratio']:.3g} x the budget fixed at t = 0"}
    return {**res, "ok": True, "why": "ok"}


def judge(out):
    """Independent judgement of a finished run (module docstring): (ok, why)."""
    a = assess(out)
    return a["ok"], a["why"]
