"""Stability matrix: short runs of stiff and extreme cases, judged and tabulated.

    /usr/bin/python3 -m yade_scripts.studies.stability [out=report] [jobs=2]      (make stability)

Every case runs a scene (``yade_scripts/block.py`` unless the case names another:
the overburden cases run ``slope.py``, the dashpot cases ``vibration.py``) on a
small block for a short time and is
classified by what the project itself did:

* ``refused``  -- the input checks (or the time-step guard) refused it, exit 2;
* ``stopped``  -- the run guard stopped it as unstable, exit 3, manifest ``failed``;
* ``stable``   -- it ran to the end, manifest ``complete``, and passed the
  independent judgement below.

Independent judgement (not the run guard's; ``assess``), from quantities fixed
before the run starts, so a run that blows up cannot raise its own bound:

* finite numbers in every output file;
* at every snapshot (the cases take them at 0, 1/4, 1/2 and 3/4 of t_end and at
  the end) every particle centre inside the judged box (``judge_box``): the cube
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

  with U_i = -m_i g.p (g = ice.gravity_vector(g, tilt) from the manifest), plus,
  with water, the buoyancy potential rho_w g V_i int_z^(level + r) f(z') dz'
  (f the submerged fraction of engines/water.py, V_i = m_i / rho), minimised
  per particle over the box (at most m_i g (z_i0 - z_lo) + rho_w g V_i
  (level + r_i - z_lo)).  Ekin(0) is the larger of the t = 0 record and the t = 0
  snapshot's velocities (vibration.py starts in a velocity mode); the prestress
  is set after the t = 0 record, so its energy is bounded separately by every
  initial bond N_b at the largest prestress bond force F_p; F_ob is the total
  overburden force (along +x) from the manifest.  Local damping, the dashpot,
  drag and fracture only remove energy.

MARGIN = 0.1 covers the integration error: YADE's leapfrog reads velocities half
a step behind positions, so an undamped free vibration (vibration.py, 6 m block,
no dashpot, 0.5 s) reaches max Ekin / budget = 1.000 at dt = 0.3 x the guard's
limit and 1.013 at dt = the limit; every stable case of the matrix stays at or
below 1.000 (the vibration cases at t = 0; the largest after t = 0 is 0.985),
the gravity cases below 0.17.  The blown-up runs reach 1.32 (3D block at 1.5 x
the limit) to 3e10, and the undamped vibration at 1.1 x the limit 2e3.

A case that the project let finish but that fails this judgement is ``MISSED``
-- the matrix exists to show there are none.  The dt sweep also checks the
guard: the largest stable dt factor must lie within 1.5 of the guard's limit.
"""
import csv
import json
import math
import os
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BASE2 = ["Lx=6", "Lz=6", "t_end=0.5"]
CUBE3 = ["dim=3", "Lx=4", "Ly=4", "Lz=4"]
BASE3 = CUBE3 + ["t_end=0.3"]
SLOPE = ["Lx=40", "Lz=10", "a=2", "t_end=1.0", "creep=0", "bed_length=200", "anchor_top=10"]


def cases():
    c = []
    for E in ("1e8", "1e9", "1e10", "1e11"):
        c.append(("E", E, BASE2 + [f"E={E}"]))
    for f in (0.1, 0.5, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5):
        c.append(("dt/limit", f"{f:g} (override)", BASE2 + [f"dt_factor={f}", "allow_unstable_dt=1", "local_damping=0"]))
    c.append(("dt/limit", "1.2 (no override)", BASE2 + ["dt_factor=1.2"]))
    for e in ("1e-5", "1e-4", "1e-3", "1e-2"):
        c.append(("eps_c", e, BASE2 + [f"eps_c={e}"]))
    for A in ("1e-20", "1e-18", "1e-16"):
        c.append(("A_sim (creep)", A, BASE2 + ["creep=1", f"A={A}"]))
    c.append(("water", "level 2x block height", BASE2 + ["water=1", "floor=none", "water_level=12", "damp_gravity=1"]))
    c.append(("water", "level 2x block, undamped", BASE2 + ["water=1", "floor=none", "water_level=12",
                                                            "local_damping=0"]))
    c.append(("friction", "0 on a 0.3 rad slope", BASE2 + ["floor=frictionless", "tilt=0.3"]))
    c.append(("friction", "10 on a 0.3 rad slope", BASE2 + ["floor_friction=10", "friction=10", "tilt=0.3"]))
    for a in ("0.25", "1", "5"):
        L = 6 * float(a)
        c.append(("a (m)", a, [f"a={a}", f"Lx={L}", f"Lz={L}", "t_end=0.5"]))
    c.append(("dim", "3", BASE3))
    for f in (1.2, 1.5, 2.0, 3.0):
        c.append(("dt/limit 3D", f"{f:g} (override)", CUBE3 + ["t_end=1.0", f"dt_factor={f}", "allow_unstable_dt=1",
                                                               "local_damping=0"]))
    # overburden on the upper edge of a slope block (yade_scripts/slope.py, creep off, short)
    for ob in ("1", "3", "10"):
        c.append(("overburden (x hydrostatic)", ob, SLOPE + [f"overburden={ob}"], "slope"))
    c.append(("overburden (x hydrostatic)", "10, frictionless bed",
              [w for w in SLOPE if not w.startswith("anchor_top")] + ["overburden=10", "anchor_top=0"], "slope"))
    # initial stress and contact dashpots (calving options) on a block in water
    c.append(("prestress", "cryostatic, in water", BASE2 + ["water=1", "water_level=4", "prestress=cryostatic",
                                                           "local_damping=0"]))
    c.append(("dashpot", "C' = 1e5 N s/m, D = 0", BASE2 + ["dashpot=1"], "vibration"))
    c.append(("dashpot", "C' = 1e7 N s/m, D = 0", ["Lx=6", "Lz=6", "t_end=0.02", "dashpot=1",
                                                                  "contact_damping=1e7"], "vibration"))
    c.append(("dashpot", "C' = 1e7 N s/m, dt 2x its limit", ["Lx=6", "Lz=6", "t_end=0.02", "dashpot=1",
                                                              "contact_damping=1e7", "dt=3e-5",
                                                              "allow_unstable_dt=1"], "vibration"))
    c.append(("dashpot", "C' = 1e7 N s/m, dt 3x its limit", ["Lx=6", "Lz=6", "t_end=0.02", "dashpot=1",
                                                              "contact_damping=1e7", "dt=4.3e-5",
                                                              "allow_unstable_dt=1"], "vibration"))
    c.append(("input", "E=-1", BASE2 + ["E=-1"]))
    c.append(("input", "dt=1 s", BASE2 + ["dt=1.0"]))
    return c


_PROBES, _LOCK = {}, threading.Lock()


def probe_limit(words, tmp):
    """The guard's dt limit for a case (a zero-length run of the same block), cached."""
    w = [x for x in words if not x.startswith(("t_end", "dt_factor", "allow_unstable", "local_damping"))]
    with _LOCK:
        if tuple(w) not in _PROBES:
            _PROBES[tuple(w)] = _probe(w, os.path.join(tmp, f"probe_{len(_PROBES)}"))
        return _PROBES[tuple(w)]


def _probe(w, out):
    p = subprocess.run([sys.executable, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", *w,
                        "t_end=1e-6"], capture_output=True, text=True,
                       env=dict(os.environ, CI="1", OMP_NUM_THREADS="1"))
    if p.returncode:
        raise RuntimeError(f"probe of {w} failed: {p.stderr.strip().splitlines()[-1]}")
    with open(os.path.join(out, "manifest.json")) as f:
        return json.load(f)["dt_limit"]


MARGIN = 0.1     # relative allowance for integration error on the energy budget (module docstring)


def _value(params, name, default=None):
    """A parameter value from a manifest's ``parameters`` (``{name: {"value": v}}``) or a plain dict."""
    v = params.get(name, default)
    return v.get("value", default) if isinstance(v, dict) else v


def has_water(params):
    """Water as engines/scene.has_water decides it: ``water=1``, or a scene that always has it."""
    return bool(_value(params, "water", "water_level" in params))


def judge_box(pos, radius, params, L):
    """(lo, hi): the region the judge lets particle centres reach [m].

    The cube of half-width 10 L + 100 m about the origin (L the largest block
    size); with a floor (``floor`` not ``none``) z is bounded below by the
    lowest particle bottom at t = 0 (the floor's top, engines/ice.py)."""
    pos, radius = np.asarray(pos, float), np.asarray(radius, float)
    B = 10.0 * float(L) + 100.0
    lo, hi = np.full(3, -B), np.full(3, B)
    if _value(params, "floor", "none") != "none":
        lo[2] = float((pos[:, 2] - radius).min())
    return lo, hi


def _buoyancy_potential(z, r, level):
    """Potential of the buoyancy force rho_w g V f(z) per unit rho_w g V [m]: the
    integral of the submerged fraction f (engines/water.py) from z up to where it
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
      potential of gravity (ice.gravity_vector(g, tilt)) and, with water, of
      buoyancy rho_w g V_i f(z) upwards (V_i = m_i / rho, the volume the mass
      stands for, as engines/water.py uses): U_i = m_i g z + rho_w g V_i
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
    gv = np.array([g * np.sin(tilt), 0.0, -g * np.cos(tilt)])           # engines/ice.gravity_vector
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
    largest prestress bond force F, F^2 / (2 kn) each (engines/ice.prestress shifts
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
    import pandas as pd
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
    """Independent judgement of a finished run (see module docstring): (ok, why)."""
    a = assess(out)
    return a["ok"], a["why"]


def run_case(item, tmp):
    group, label, words = item[:3]
    scene = item[3] if len(item) > 3 else "block"
    words = list(words)
    if any(w.startswith("dt_factor=") for w in words):
        f = float([w for w in words if w.startswith("dt_factor=")][0].split("=")[1])
        words = [w for w in words if not w.startswith("dt_factor=")]
        words.append(f"dt={f * probe_limit(words, tmp)!r}")
    if scene != "slope" and not any(w.startswith("snapshots=") for w in words):
        # the judgement starts from the t = 0 state, and checks the box at every snapshot
        # (slope.py takes snapshots at 0, 1/4, 1/2 and 3/4 of t_end by itself)
        te = [float(w.split("=", 1)[1]) for w in words if w.startswith("t_end=")]
        words.append("snapshots=" + (",".join(f"{f * te[0]:g}" for f in (0, 0.25, 0.5, 0.75)) if te else "0"))
    out = os.path.join(tmp, f"{group}_{label}".replace(" ", "_").replace("/", "-").replace("(", "").replace(")", ""))
    t0 = time.time()
    p = subprocess.run([sys.executable, os.path.join(ROOT, "yade_scripts", f"{scene}.py"), f"out={out}", *words],
                       capture_output=True, text=True, env=dict(os.environ, CI="1", OMP_NUM_THREADS="1"))
    wall = time.time() - t0
    msg = [ln for ln in p.stderr.strip().splitlines() if ln.startswith(("error", "warning"))]
    msg = msg[-1] if msg else ""
    man = os.path.join(out, "manifest.json")
    status = json.load(open(man))["status"] if os.path.exists(man) else "none"
    a = {}
    if p.returncode == 0 and status == "complete":
        a = assess(out)
    elif os.path.exists(os.path.join(out, "timeseries.csv")):     # a stopped run's ratio, for the table
        try:
            a = assess(out)
        except (OSError, KeyError, ValueError, IndexError):
            a = {}
    if p.returncode == 2:
        verdict = "refused"
    elif p.returncode == 3:
        verdict = "stopped" if status == "failed" else "BAD (exit 3 without failed manifest)"
    elif p.returncode == 0 and status == "complete":
        verdict = "stable" if a["ok"] else f"MISSED ({a['why']})"
    else:
        verdict = f"BAD (exit {p.returncode}, manifest {status})"
    ratio = a.get("ratio")
    dt = json.load(open(man)).get("dt") if os.path.exists(man) else None
    lim = json.load(open(man)).get("dt_limit") if os.path.exists(man) else None
    return {"group": group, "case": label, "verdict": verdict, "exit": p.returncode, "manifest": status,
            "dt_over_limit": (dt / lim) if dt and lim else None, "ekin_over_budget": ratio,
            "wall_s": round(wall, 1), "message": msg, "words": f"{scene}.py " + " ".join(words)}


def main(argv):
    opts = dict(a.split("=", 1) for a in argv)
    out = opts.get("out", os.path.join(ROOT, "report"))
    jobs = int(opts.get("jobs", 2))
    tmp = os.path.join(ROOT, "runs", "stability")
    os.makedirs(tmp, exist_ok=True)
    os.makedirs(out, exist_ok=True)
    with ThreadPoolExecutor(jobs) as ex:
        rows = list(ex.map(lambda c: run_case(c, tmp), cases()))
    cols = ["group", "case", "verdict", "exit", "manifest", "dt_over_limit", "ekin_over_budget", "wall_s", "message",
            "words"]
    with open(os.path.join(out, "stability.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    largest = {}
    for g in ("dt/limit", "dt/limit 3D"):
        dts = [r for r in rows if r["group"] == g and "override" in r["case"] and "no" not in r["case"]]
        stable_f = [float(r["case"].split()[0]) for r in dts if r["verdict"] == "stable"]
        largest[g] = max(stable_f) if stable_f else float("nan")
    lines = ["# Stability matrix", "", "Generated by `make stability` (engines/stability.py); each case is a short "
             "run of `yade_scripts/block.py` (overburden cases: `slope.py`; dashpot cases: `vibration.py`). Verdicts: refused (input or dt guard, exit 2), stopped (run guard, "
             "exit 3, manifest failed), stable (complete and passed the independent judgement), MISSED (complete "
             "but judged unstable).  max Ekin / budget: the largest kinetic energy of the run over the energy "
             f"budget fixed at t = 0 (a complete run passes up to {1 + MARGIN:g}; for a stopped run, up to where it "
             "stopped).", "",
             "| group | case | verdict | dt / guard limit | max Ekin / budget | wall (s) | message |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        d = f"{r['dt_over_limit']:.2f}" if r["dt_over_limit"] else ""
        e = f"{r['ekin_over_budget']:.3g}" if r["ekin_over_budget"] is not None else ""
        lines.append(f"| {r['group']} | {r['case']} | {r['verdict']} | {d} | {e} | {r['wall_s']} | "
                     f"{r['message'][:110]} |")
    missed = [r for r in rows if r["verdict"].startswith(("MISSED", "BAD"))]
    for g, v in largest.items():
        lines.append("")
        lines.append(f"Largest stable dt ({g}): {v:g} x the guard's limit "
                     f"({'within' if v <= 1.5 else 'NOT within'} the factor 1.5).")
    lines += ["", f"Cases missed or mis-marked: {len(missed)}."]
    with open(os.path.join(out, "stability.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 1 if missed or not all(v <= 1.5 for v in largest.values()) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
