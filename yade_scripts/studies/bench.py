"""Cost of every scene against the same scene stepped by YADE's stock engines alone, measured in
one run, interleaved and repeated, with each engine's share of the wall time.

    /usr/bin/python3 -m yade_scripts.studies.bench [quick=1] [repeat=3] [only=calving,slope] [record_steps=N] [out=bench]
                                                                                                 (make bench)

For each case the scene is built exactly as its script builds it (parameters, block, bonds,
``build(sim)``, ``engines(sim)``), then run ``repeat`` times in turn, each time from a fresh build:

* **bare**: ``O.run(N, True)`` with only the block's stock engines (ForceResetter, collider,
  interaction loop, NewtonIntegrator);
* **project**: the scene's own engine list driven by the project's runner for the same N steps
  (Python stepping, stability checks, records as often as in the scene's own run, snapshots);
  the end checkpoint, a once-per-run cost, is timed apart and left out.

Bare and project alternate, so machine noise lands on both.  YADE's engine timers
(``O.timingEnabled``) give each engine's time in the project runs; what is left of the wall time
is the runner's own: "records" (timeseries rows, the bond scan, snapshots) and "runner" (stepping
from Python, stability checks, progress).  Writes ``out``/bench.csv
(one row per run) and prints a markdown table: the median ratio project/bare with its min-max
range, the median cost per particle-step, and the shares.
"""
import os
import statistics
import sys
import tempfile
import time

from engines.run import scene as S
from engines.run.launch import load_scene
from engines.run.params import Param, ParamError, fail, parse
from engines.yade import env as yade_env

TABLE = {p.name: p for p in (
    Param("quick", bool, False, "-", "a fifth of the steps (at least 200) and, unless repeat is given, 2 repeats per case", "choice"),
    Param("repeat", int, 3, "-", "bare/project pairs per case", "choice (the spread is visible from 3)",
          lo=1, hi=50),
    Param("out", str, "bench", "-", "folder of bench.csv (relative to the checkout's root)", "choice"),
    Param("report", str, "-", "-", "markdown page of the table, relative to the checkout's root (make bench: "
          "report/bench.md; '-': none)", "choice"),
    Param("only", str, "", "-", "comma-separated scenes to bench (block, calving, slope, spreading, glen_creep); "
          "empty: all", "choice"),
    Param("record_steps", int, 0, "steps", "records every this many steps instead of as often as in the scene's "
          "own run (0); shows the runner's stepping and checks without the records' cost", "choice",
          lo=0, hi=10 ** 7),
)}

# (name, scene, overrides, steps): every paper scene at its defaults, and elastic blocks of 1e2-1e4 particles
CASES = [
    ("block 2D 100 particles", "block", ["Lx=10", "Lz=10"], 5000),
    ("block 2D 30 m x 30 m", "block", ["Lx=30", "Lz=30"], 3000),
    ("block 2D 200 m x 50 m", "block", ["Lx=200", "Lz=50"], 1000),
    ("block 3D 20 m cube", "block", ["dim=3", "Lx=20", "Ly=20", "Lz=20"], 500),
    ("calving (defaults: the full model)", "calving", [], 2000),
    ("calving (water only: YADE's rule, local damping)", "calving", ["fracture_rule=yade", "dashpot=0", "local_damping=-1"], 2000),
    ("calving (dashpot C' full, YADE's rule)", "calving", ["fracture_rule=yade"], 2000),
    ("calving (HiDEM's fracture rule, local damping)", "calving", ["dashpot=0", "local_damping=-1"], 2000),
    ("slope (creep)", "slope", [], 2000),
    ("slope (creep, read pass)", "slope", ["creep_read=yade"], 2000),
    ("spreading (creep, flips)", "spreading", [], 4000),
    ("spreading (read pass)", "spreading", ["creep_read=yade"], 4000),
    ("glen_creep 2D (creep)", "glen_creep", [], 4000),
    ("glen_creep 2D (read pass)", "glen_creep", ["creep_read=yade"], 4000),
]
STOCK = ("ForceResetter", "InsertionSortCollider", "InteractionLoop", "NewtonIntegrator")


def build(mod, name, words, out):
    """The scene built and bonded as its script builds it, ready to step; (sim, runner)."""
    run, setup, st = S.prepare(name, mod.TABLE, argv=[f"out={out}", *words], check=getattr(mod, "check", None))
    run.quiet = True
    sim, domain = S.begin(run, setup, st, mod.engines, getattr(mod, "build", None))
    return sim, run, domain


def bare(mod, name, words, n, tmp):
    sim, run, _ = build(mod, name, words, os.path.join(tmp, "bare"))
    O, b = sim.O, sim.block
    O.engines = [b.resetter, b.collider, b.interactions, b.newton]
    O.run(10, True)
    t0 = time.perf_counter()
    O.run(n, True)
    return time.perf_counter() - t0, sim


def project(mod, name, words, n, tmp, record_steps=0):
    sim, run, domain = build(mod, name, words, os.path.join(tmp, "project"))
    O = sim.O
    dt = sim.setup.dt
    if record_steps:
        run.p["record_every"] = record_steps * dt
    elif not run.p["record_every"]:          # records as often as in the scene's own run: 200 over its t_end
        run.p["record_every"] = run.p["t_end"] / 200.0
    run.p["t_end"] = O.time + n * dt
    ck = [0.0]                               # the end checkpoint is a once-per-run cost: timed apart
    save = run.checkpoint

    def timed_checkpoint(*a):
        t = time.perf_counter()
        save(*a)
        ck[0] += time.perf_counter() - t
    run.checkpoint = timed_checkpoint
    O.timingEnabled = True
    t0 = time.perf_counter()
    it0 = O.iter
    run.run(dt, engines_state=sim.engines_state, domain=domain)
    wall = time.perf_counter() - t0 - ck[0]
    shares, calls = {}, {}
    for e in O.engines:
        key = getattr(e, "label", "") if type(e).__name__ == "PyRunner" else type(e).__name__
        shares[key] = shares.get(key, 0.0) + e.execTime * 1e-9
        calls[key] = calls.get(key, 0) + e.execCount
    O.timingEnabled = False
    # the creep pass's cost per bond and pass [s], the figure of issue 18's goal (bonds at the start)
    per_bond = shares["creep"] / (calls["creep"] * run.info["bonds_initial"]) if calls.get("creep") else None
    shares["records"] = run.wall_records      # timeseries rows and snapshots (the bond scan, files)
    return wall, O.iter - it0, shares, per_bond, sim


def main(argv):
    try:
        opts, given = parse(TABLE, argv)
    except ParamError as e:
        fail(e)
    out = os.path.join(S.root_dir(), opts["out"])
    repeat = 2 if opts["quick"] and "repeat" not in given else opts["repeat"]
    only = [x for x in opts["only"].split(",") if x]
    known = sorted({c[1] for c in CASES})
    for x in only:
        if x not in known:
            fail(ParamError("only", f"{x!r} is not one of {', '.join(known)}"))
    yade_env.load(1)
    rows, table = [], []
    for label, name, words, n in CASES:
        if only and name not in only:
            continue
        if opts["quick"]:
            n = max(200, n // 5)
        mod = load_scene(name)
        ratios, bare_us, shares_all, creep_us = [], [], [], []
        for k in range(repeat):
            with tempfile.TemporaryDirectory() as tmp:
                tb, sim = bare(mod, name, words, n, tmp)
                tp, steps, shares, per_bond, sim = project(mod, name, words, n, tmp, opts["record_steps"])
            if per_bond is not None:
                creep_us.append(1e6 * per_bond)
            npart = sim.setup.packing.n
            r = (tp / steps) / (tb / n)
            ratios.append(r)
            bare_us.append(1e6 * tb / (n * npart))
            runner = tp - sum(shares.values())
            shares = {**shares, "runner": runner}       # Python stepping, checks, progress
            shares_all.append({kk: v / tp for kk, v in shares.items()})
            rows.append([label, k, npart, n, steps, tb, tp, r, 1e6 * per_bond if per_bond is not None else ""]
                        + [f"{kk}={v / tp:.4f}" for kk, v in shares.items()])
            print(f"[bench] {label} #{k + 1}: bare {tb:.2f} s, project {tp:.2f} s, ratio {r:.2f}", file=sys.stderr,
                  flush=True)
        keys = list(shares_all[0])
        med = {kk: statistics.median(s.get(kk, 0.0) for s in shares_all) for kk in keys}
        py = {kk: v for kk, v in med.items() if kk not in STOCK}
        table.append((label, npart, statistics.median(ratios), min(ratios), max(ratios), statistics.median(bare_us),
                      ", ".join(f"{kk} {100 * v:.0f} %" for kk, v in sorted(py.items(), key=lambda x: -x[1])
                                if v >= 0.005),
                      100 * sum(v for kk, v in med.items() if kk in STOCK),
                      f"{statistics.median(creep_us):.2f}" if creep_us else "-"))
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "bench.csv"), "w") as f:
        f.write("case,repeat,particles,steps_bare,steps_project,bare_s,project_s,ratio,creep_us_per_bond_pass,shares\n")
        for r in rows:
            f.write(",".join(f'"{x}"' if isinstance(x, str) and "," in x else str(x) for x in r[:9])
                    + "," + ";".join(r[9:]) + "\n")
    lines = [f"| case | particles | project / bare (median, min-max of {repeat}) | bare µs/particle-step | "
             "stock engines' share | Python engines and runner | creep µs per bond and pass |",
             "|---|---|---|---|---|---|---|"]  # records: rows and snapshots; runner: Python stepping, checks
    for t in table:
        lines.append(f"| {t[0]} | {t[1]} | {t[2]:.2f} ({t[3]:.2f}-{t[4]:.2f}) | {t[5]:.3f} | {t[7]:.0f} % | {t[6]} "
                     f"| {t[8]} |")
    print("\n".join(lines))
    if opts["report"] != "-":
        write_report(os.path.join(S.root_dir(), opts["report"]), lines, repeat, opts)
    return 0


def write_report(path, lines, repeat, opts):
    """The table as a markdown page, with how and where it was measured."""
    import platform
    from engines.run.outputs import git_revision
    head = ["# Cost of the scenes against bare YADE (make bench)", "",
            f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} at {git_revision(S.root_dir())} on "
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, one thread; {repeat} bare/project "
            f"pairs per case, interleaved{', a fifth of the steps' if opts['quick'] else ''}"
            f"{', records every %d steps' % opts['record_steps'] if opts['record_steps'] else ''}.  Ratio: the "
            "project's wall time per step over bare YADE's (the block's stock engines alone, yade_scripts/studies/"
            "bench.py).  Shares: YADE's engine timers in the project runs; records are the timeseries rows, their "
            "bond scan and the snapshots; runner is the Python stepping and checks.", ""]
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(head + lines) + "\n")
    os.replace(path + ".tmp", path)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
