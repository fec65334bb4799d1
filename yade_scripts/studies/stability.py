"""Stability matrix: short runs of stiff and extreme cases, judged and tabulated.

    /usr/bin/python3 -m yade_scripts.studies.stability [out=report] [jobs=2] [runs=runs/stability]  (make stability)

Every case runs a scene (``yade_scripts/block.py`` unless the case names another:
the overburden cases run ``slope.py``, the dashpot cases ``vibration.py``) on a
small block for a short time, through engines/run/launch.py, and is classified
by what the project itself did:

* ``refused``  -- the input checks (or the time-step guard) refused it, exit 2;
* ``stopped``  -- the run guard stopped it as unstable, exit 3, manifest ``failed``;
* ``stable``   -- it ran to the end, manifest ``complete``, and passed the
  independent judgement of analysis/stability_judge.py (a budget on its kinetic
  energy fixed at t = 0, particles inside a box fixed at t = 0, finite output);
* ``MISSED``   -- it ran to the end but fails that judgement: the matrix exists to
  show there are none.

The dt sweep also checks the guard: the largest stable dt factor must lie within
1.5 of the guard's limit.  Writes ``stability.csv`` and ``stability.md`` to ``out``;
the options are ``TABLE``.
"""
import csv
import os
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

from analysis.stability_judge import MARGIN, assess
from engines.run import launch, params
from engines.run.params import Param, ParamError

ROOT = launch.ROOT
TABLE = {p.name: p for p in (
    Param("out", str, "report", "-", "folder of stability.md and stability.csv (relative to the checkout's root)",
          "choice"),
    Param("jobs", int, 2, "-", "cases run at a time", "choice", lo=1, hi=64),
    Param("runs", str, "runs/stability", "-", "folder of the cases' runs (relative to the checkout's root)", "choice"),
)}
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
    r = launch.run_scene("block", out, w + ["t_end=1e-6"])
    if r.rc:
        raise RuntimeError(f"probe of {w} failed: {r.last_line()}")
    return r.manifest["dt_limit"]


def run_case(item, tmp):
    """Run one case of cases() and classify it: a row of the table."""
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
    r = launch.run_scene(scene, out, words)
    man = r.json("manifest.json", None) or {}
    status = man.get("status", "none")
    a = {}
    if r.rc == 0 and status == "complete":
        a = assess(out)
    elif os.path.exists(os.path.join(out, "timeseries.csv")):     # a stopped run's ratio, for the table
        try:
            a = assess(out)
        except (OSError, KeyError, ValueError, IndexError):
            a = {}
    if r.rc == 2:
        verdict = "refused"
    elif r.rc == 3:
        verdict = "stopped" if status == "failed" else "BAD (exit 3 without failed manifest)"
    elif r.rc == 0 and status == "complete":
        verdict = "stable" if a["ok"] else f"MISSED ({a['why']})"
    else:
        verdict = f"BAD (exit {r.rc}, manifest {status})"
    dt, lim = man.get("dt"), man.get("dt_limit")
    return {"group": group, "case": label, "verdict": verdict, "exit": r.rc, "manifest": status,
            "dt_over_limit": (dt / lim) if dt and lim else None, "ekin_over_budget": a.get("ratio"),
            "wall_s": round(r.wall_s, 1), "message": r.last_line(("error", "warning")),
            "words": f"{scene}.py " + " ".join(words)}


def main(argv):
    try:
        opts, _ = params.parse(TABLE, argv)
    except ParamError as e:
        params.fail(e)
    out, jobs, tmp = os.path.join(ROOT, opts["out"]), opts["jobs"], os.path.join(ROOT, opts["runs"])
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
    lines = ["# Stability matrix", "", "Generated by `make stability` (yade_scripts/studies/stability.py); each case is a short "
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
