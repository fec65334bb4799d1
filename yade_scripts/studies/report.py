"""Error against run time: work-precision report of every verification with an outside reference.

    /usr/bin/python3 -m yade_scripts.studies.report [out=report] [quick=1] [only=modulus,draft] [jobs=1]
                                                    [render=1] [runs=FOLDER]                (make report)

This module holds the catalogue of verifications (scene, base case, knobs, how the
error is read from a run) and runs the sweeps through engines/run/launch.py;
analysis/work_precision.py turns the rows into recommendations, plots and
report.md.  The method: docs/report_method.md.  The options: ``TABLE``.
"""
import json
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from analysis import work_precision as wp
from engines.run import launch, params
from engines.run.params import Param, ParamError

from .regress import lookup

ROOT = launch.ROOT

TABLE = {p.name: p for p in (
    Param("out", str, "report", "-", "folder of report.md, the plots, CSVs and report_meta.json (relative to the "
          "checkout's root)", "choice"),
    Param("quick", bool, False, "-", "smoke run: two values per knob on cheap bases, no optional entries", "choice"),
    Param("only", str, "", "-", "comma-separated verifications to rerun; the others' CSVs are kept (default: all)",
          "choice"),
    Param("jobs", int, 1, "-", "runs at a time (wall time is the quantity measured: 1 on a shared machine)",
          "choice", lo=1, hi=64),
    Param("render", bool, False, "-", "rebuild the plots and report.md from the CSVs in out, without running",
          "choice"),
    Param("runs", str, "", "-", "folder of the runs (default runs/report, runs/report_quick with quick=1)",
          "choice"),
)}


# ------------------------------------------------------------------ definitions
@dataclass
class Knob:
    name: str             # shown in the plot legend and the tables
    values: list          # swept values (the base value among them)
    words: object         # value -> key=value words that replace/extend the base words
    base: object          # the base value
    quick: list = None    # values in quick mode (default: base and one other)


@dataclass
class Verification:
    name: str
    title: str
    scene: str
    reference: str        # the outside reference, in words
    base: list            # key=value words of the base case
    error: object         # (summary, manifest) -> (signed relative error, 1-sigma or None); KeyError if absent
    knobs: list
    quick_base: list = None
    optional: bool = False
    requires: str = None  # a file (relative to ROOT) the verification needs, for optional entries
    note: str = ""


def merge(base, words):
    """Base words with those in `words` replacing the same keys (order kept)."""
    keys = {w.split("=", 1)[0] for w in words}
    return [w for w in base if w.split("=", 1)[0] not in keys] + list(words)


def dt_knob(values=(0.1, 0.2, 0.3, 0.5, 0.7, 0.9), quick=(0.3, 0.9), extra=None):
    return Knob("dt / stable limit", list(values), lambda f: [f"dt_safety={f:g}"] + (extra(f) if extra else []),
                0.3, list(quick))


def a_knob(values, base=1.0, quick=None, extra=None):
    return Knob("particle diameter a (m)", list(values), lambda a: [f"a={a:g}"] + (extra(a) if extra else []),
                base, list(quick or [base, values[0]]))


def threads_knob(quick=False):
    """threads 1 and 2; in quick mode 2 threads only where asked (on a shared 2-core machine a 2-thread
    run can take ten times as long as a 1-thread one, see the report)."""
    return Knob("threads", [1, 2], lambda n: [f"threads={n}"], 1, [1, 2] if quick else [1])


def rel(key, ref_key=None, ref=None, sigma_key=None):
    """Error from summary[key] (already a relative error if no reference is given)."""
    def f(s, m):
        v = float(lookup(s, key))
        if ref_key is None and ref is None:
            err = v
        else:
            r = float(lookup(s, ref_key)) if ref_key else ref
            err = v / r - 1.0
        sig = None
        if sigma_key:
            sig = float(lookup(s, sigma_key))
            if ref_key or ref:
                sig /= abs(r)
        return err, sig
    return f


def spreading_error(s, m):
    """Relative error of the base-width growth by the last comparison time against the FEM."""
    from analysis import spreading_compare as sc
    out = m["parameters"]["out"]["value"]
    run = sc.load_run(out if os.path.isabs(out) else os.path.join(ROOT, out))
    W, _, H = run["size"]
    fem, _ = sc.fem_outlines(W, H, rho=run["rho"], g=run["g"], A=run["A_phys"], out_years=run["out_years"],
                             cache_dir=sc.FEM_DEFAULT_CACHE)
    rows, _ = sc.compare(run, fem)
    r0 = rows[0]
    last = [r for r in rows if r["t_years"] > 0 and r["base_width_particle_m"] == r["base_width_particle_m"]]
    if not last:
        raise KeyError("no comparison time after t = 0 reached")
    r = last[-1]
    gp = r["base_width_particle_m"] - r0["base_width_particle_m"]
    gf = r["base_width_fem_m"] - r0["base_width_fem_m"]
    return gp / gf - 1.0, None


# spreading.py's default A_sim, and the run length that reaches 3 physical years at it
SPREAD_A, SPREAD_T_END = 7.59e-19, 300.0


def spreading_t_end(A=SPREAD_A):
    """t_end word that keeps the spreading run at 3 physical years when A_sim changes (t_phys ~ t A)."""
    return f"t_end={SPREAD_T_END * SPREAD_A / A:.6g}"


def glen_error(s, m):
    """Relative error of the measured rate factor against the requested A, and its 1-sigma."""
    return float(s["A_measured"]) / float(s["A_requested"]) - 1.0, float(s["A_measured_err"]) / float(s["A_requested"])


# Glen: a single stress at the calibrated A; the run lasts `relax` relaxation times 1/lambda and the
# melt pass interval K*dt is held at the base case's (K0 steps at the base dt), as make glen does.
GLEN_STRESS, GLEN_A, GLEN_C = 1.7e5, 8e-20, 3.96
GLEN_K0 = 120


def glen_lambda(A):
    return (A / GLEN_C) * 1e9 * GLEN_STRESS ** 2


def glen_words(A=GLEN_A, relax=3.0):
    return [f"stress={GLEN_STRESS:g}", f"A={A:g}", f"t_end={relax / glen_lambda(A):.4g}"]


def verifications():
    v = []
    # -- elastic modulus: static tension of the 20 m x 8 m bar, damped to rest
    v.append(Verification(
        "modulus", "Young's modulus (static tension, 2D bar 20 m x 8 m)", "tension",
        "E = 1e9 Pa (the material's modulus the bonds are calibrated to)",
        ["load=static"], rel("E_rel_error"),
        [dt_knob(), a_knob([2.0, 1.0, 0.5, 0.25], quick=[1.0, 2.0]),
         Knob("run length t_end (s)", [0.1, 0.2, 0.5, 1.0], lambda t: [f"t_end={t:g}"], 0.5, [0.5, 0.2]),
         threads_knob(quick=True)]))
    # -- fracture strain: pull to failure; grip strain at peak force
    v.append(Verification(
        "fracture", "Fracture strain (pull to failure, 2D bar 20 m x 8 m)", "tension",
        "eps_c = 3e-4 (the bond fracture strain asked for)",
        ["load=pull", "t_end=0.6", "local_damping=0.2", "record_every=0.0015"], rel("eps_fail_rel_error"),
        [dt_knob(), a_knob([2.0, 1.0, 0.5], quick=[1.0, 2.0]),
         Knob("record spacing (strain, 1e-6)", [6.0, 3.0, 1.5, 0.6, 0.3],
              lambda d: [f"record_every={d * 1e-6 / 1e-3:.6g}"], 1.5, [1.5, 6.0]),
         Knob("strain rate (1/s)", [3e-4, 1e-3, 3e-3, 1e-2],
              lambda r: [f"strain_rate={r:g}", f"t_end={0.6e-3 / r:.6g}", f"record_every={1.5e-6 / r:.6g}"],
              1e-3, [1e-3, 1e-2]),
         threads_knob()],
        quick_base=["load=pull", "t_end=0.6", "local_damping=0.2", "record_every=0.0015"]))
    # -- buoyancy: undamped floating 10 m block, draft over the last quarter of the run
    v.append(Verification(
        "draft", "Buoyancy draft (floating 2D block 10 m x 10 m, undamped)", "block",
        "draft / height = rho_i / rho_w = 917/1028 (Archimedes)",
        ["Lx=10", "Lz=10", "water=1", "floor=none", "water_level=9.0", "local_damping=0", "t_end=5",
         "record_every=0.05"], rel("draft_fraction", ref_key="archimedes_fraction"),
        [dt_knob(), a_knob([2.0, 1.0, 0.5], quick=[1.0, 2.0]),
         Knob("water period K (steps)", [1, 3, 10, 30, 100], lambda k: [f"water_period={k}"], 10, [10, 100]),
         Knob("run length t_end (s)", [2.5, 5.0, 10.0, 20.0, 30.0], lambda t: [f"t_end={t:g}"], 5.0, [5.0, 2.5]),
         threads_knob()]))
    # -- Glen's law: uniaxial compression at one stress, calibrated A, n = 3
    v.append(Verification(
        "glen", f"Glen's-law strain rate (2D creep test 16 m x 16 m, sigma = {GLEN_STRESS:g} Pa)", "glen_creep",
        f"eps_e_rate = A tau_e^3 with the requested A = {GLEN_A:g} Pa^-3 s^-1 and n = 3 (Glen's law)",
        glen_words(), glen_error,
        [dt_knob(extra=None), a_knob([2.0, 1.0, 0.5], quick=[1.0, 2.0]),
         Knob("melt period K (steps)", [5, 20, 60, 120, 300, 600], lambda k: [f"melt_period={k}"], GLEN_K0,
              [120, 600]),
         Knob("A_sim (Pa^-3 s^-1)", [2e-20, 8e-20, 3.2e-19, 1.28e-18, 5.12e-18], lambda A: glen_words(A), GLEN_A,
              [8e-20, 1.28e-18]),
         Knob("run length (relaxation times)", [1.5, 3.0, 6.0, 12.0], lambda r: glen_words(relax=r), 3.0,
              [3.0, 1.5]),
         threads_knob()],
        note="The rate factor's relative error is the strain rate's; its uncertainty is the scatter of the "
             "steady-rate slope over five sub-intervals. The melt pass interval K dt is held at the base's "
             f"({GLEN_K0} steps at dt_safety=0.3, a=1) when dt or a change and scaled with 1/lambda when A_sim "
             "changes; only the K sweep changes it."))
    # -- optional: continuum spreading (issue 6) and the fragment exponent (issue 4)
    v.append(Verification(
        "spreading", "Continuum spreading (Fig. 4 block, base-width growth at 3 yr against full-Stokes FEM)",
        "spreading", "the full-Stokes Glen n = 3 outline (analysis/stokes_spreading.py) of the same effective block",
        ["a=2", spreading_t_end(), "out_years=[0,3]"], spreading_error,   # a = 2 m: the report's base (Fig. 4 runs 1.5 m)
        [dt_knob((0.3, 0.6)), a_knob([1.5, 2.0, 3.0], base=2.0, quick=[2.0, 3.0]),
         Knob("melt period K (steps)", [5, 15, 45], lambda k: [f"melt_period={k}"], 15, [15, 45]),
         Knob("A_sim (Pa^-3 s^-1)", [SPREAD_A / 2, SPREAD_A, SPREAD_A * 2],
              lambda A: [f"A={A:g}", spreading_t_end(A)], SPREAD_A, [SPREAD_A, SPREAD_A * 2]),
         threads_knob()], optional=True,
        requires="analysis/spreading_compare.py",
        note="Error: (W(3 yr) - W(0)) of the particle block's base against the FEM's, relative "
             "(analysis/spreading_compare.py; the FEM runs once per effective block size and is cached "
             "in data/fem_fig4/). 3 physical years is the last comparison time before the lattice starts to "
             "re-triangulate (Delaunay flips; README Fig. 4 compares at 0, 3, 5 and 7 yr)."))
    v.append(Verification(
        "fragments", "Fragment-size exponent (calving block, Eq. 2 fit early in the event)", "calving",
        "tau = (2D-1)/D = 1.5 in 2D (crack branching and merging)",
        ["t_end=3", "early_time=2"], rel("spectra.early.free.tau", ref_key="theory_exponent",
                                        sigma_key="spectra.early.free.tau_err"),
        [dt_knob((0.1, 0.3, 0.6, 0.9)), a_knob([1.0, 2.0]),
         Knob("water period K (steps)", [1, 10, 30], lambda k: [f"water_period={k}"], 10, [10, 30]),
         threads_knob()], optional=True,
        note="The free exponent of the early (2 s) spectrum of calving.py's defaults against the "
             "crack-branching-merging 1.5. The error is the model's, not the knobs': the calving block's "
             "debris is mostly single particles and the free exponent is 3-4 (report/calving_regimes.md)."))
    return v


# ------------------------------------------------------------------ running
_LIMITS = {}


def word(words, key, default):
    """The value of the last ``key=`` word, ``default`` if there is none."""
    vals = [w.split("=", 1)[1] for w in words if w.split("=", 1)[0] == key]
    return vals[-1] if vals else default


def stable_limit(scene, words):
    """The guard's stable dt for these words (pure numpy, as the scene computes it before YADE starts)."""
    from engines.run.setup import Setup
    skip = ("t_end", "melt_period", "record_every", "dt_safety", "threads")
    key = (scene, tuple(w for w in words if w.split("=")[0] not in skip))
    if key not in _LIMITS:
        vals, _ = params.parse(launch.load_scene(scene).TABLE, list(key[1]))
        _LIMITS[key] = Setup(vals).dt_limit
    return _LIMITS[key]


def glen_pass(words):
    """melt_period keeping the base case's melt-pass interval (scaled with 1/lambda) for these words."""
    A = float(word(words, "A", GLEN_A))
    base_dt = 0.3 * stable_limit("glen_creep", glen_words())
    dt = float(word(words, "dt_safety", 0.3)) * stable_limit("glen_creep", words)
    T = GLEN_K0 * base_dt * glen_lambda(GLEN_A) / glen_lambda(A)
    return max(1, int(round(T / dt)))


def plan(ver, quick):
    """(knob name, value, words, is_base) for every run of a verification; the base once."""
    base = ver.quick_base if (quick and ver.quick_base) else ver.base
    runs = [("base", None, list(base), True)]
    for k in ver.knobs:
        values = k.values
        if quick:
            values = k.quick if k.quick is not None else [k.base] + [v for v in k.values if v != k.base][:1]
        for val in values:
            if val == k.base:
                continue
            runs.append((k.name, val, merge(base, k.words(val)), False))
    if ver.scene == "glen_creep":
        runs = [(kn, val, w if kn.startswith("melt period") else merge(w, [f"melt_period={glen_pass(w)}"]), b)
                for kn, val, w, b in runs]
    return runs


def slug(s):
    out = "".join(c if c.isalnum() or c in ".-" else "_" for c in str(s))
    while "__" in out:
        out = out.replace("__", "_")
    return out


def measure(ver, item, tmp):
    """Run one item of plan() and return its row (analysis/work_precision.py's COLS)."""
    knob, val, words, is_base = item
    out = os.path.join(tmp, ver.name, "base" if is_base else slug(f"{knob.split(' (')[0]}_{val:g}"))
    r = launch.run_scene(ver.scene, out, words)
    man = r.json("manifest.json", None) or {}
    summ = r.json("summary.json", None) if r.rc == 0 else None
    row = {"verification": ver.name, "knob": knob, "value": "" if val is None else f"{val:g}",
           "words": " ".join(words), "exit": r.rc, "status": man.get("status", "none"),
           "wall_s": man.get("wall_s", round(r.wall_s, 3)), "dt": man.get("dt"), "dt_over_limit": None,
           "steps": man.get("steps"), "particles": (man.get("info") or {}).get("particles"),
           "error": None, "abs_error": None, "sigma": None, "message": "" if r.rc == 0 else r.last_line()}
    if man.get("dt") and man.get("dt_limit"):
        row["dt_over_limit"] = man["dt"] / man["dt_limit"]
    if r.rc == 0 and summ is not None and row["status"] == "complete":
        try:
            e, s = ver.error(summ, man)
            if math.isfinite(e):
                row.update(error=e, abs_error=abs(e), sigma=s)
        except (KeyError, TypeError, ValueError, ZeroDivisionError) as ex:
            row["message"] = f"no headline number: {ex!r}"
    return row


def fingerprint_files(scenes):
    """What runs of these scenes execute: each scene script and every project module it imports
    (engines/run/deps.py), and data/calibration.json; paths relative to ROOT, sorted."""
    from engines.run.deps import closure
    files = closure([launch.scene_path(s) for s in scenes])
    return sorted(set(files) | {os.path.join("data", "calibration.json")})


def sources_fingerprint(files):
    """md5 (12 hex digits) over the names and contents of ``files`` (relative to ROOT); a missing
    file counts by its name only."""
    import hashlib
    h = hashlib.md5()
    for f in sorted(files):
        h.update(f.encode() + b"\0")
        path = os.path.join(ROOT, f)
        if os.path.exists(path):
            with open(path, "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()[:12]


def run_verification(ver, quick, tmp, jobs, log):
    """Rows of every run of a verification (the base first) and its note."""
    if ver.optional and quick:
        return [], "skipped in quick mode (optional entry: the full report checks whether it can run)."
    if ver.requires and not os.path.exists(os.path.join(ROOT, ver.requires)):
        return [], f"skipped: `{ver.requires}` is missing. {ver.note}"
    if not os.path.exists(launch.scene_path(ver.scene)):
        return [], f"skipped: scene `yade_scripts/{ver.scene}.py` is missing."
    items = plan(ver, quick)
    # the base first: if its headline number is missing (optional entries) the sweep is not run
    base = measure(ver, items[0], tmp)
    log(base)
    if base["abs_error"] is None:
        why = base["message"] or f"exit {base['exit']}"
        if ver.optional:
            return [base], f"skipped: the base run gave no error ({why}). {ver.note}"
        return [base], f"base run failed: {why}"
    alone = [it for it in items[1:] if launch.threads_of(it[2]) > 1]
    rest = [it for it in items[1:] if it not in alone]
    rows = [base]
    with ThreadPoolExecutor(max(1, jobs)) as ex:
        for r in ex.map(lambda it: measure(ver, it, tmp), rest):
            log(r)
            rows.append(r)
    for it in alone:
        r = measure(ver, it, tmp)
        log(r)
        rows.append(r)
    return rows, ver.note


def git_rev():
    from engines.run.runner import git_revision
    return git_revision(ROOT)


# ------------------------------------------------------------------ main
def render(out, meta_path):
    """Rebuild the plots and report.md from the CSVs of the last run (render=1; no simulation)."""
    meta = {"quick": False, "jobs": 1, "notes": {}, "total_s": float("nan"), "rev": None}
    if os.path.exists(meta_path):
        with open(meta_path) as f:
            meta.update(json.load(f))
    results = []
    for ver in verifications():
        path = os.path.join(out, f"report_{ver.name}.csv")
        if os.path.exists(path):
            rows = wp.read_csv(path)
            wp.plot(os.path.join(out, f"report_{ver.name}.png"), ver, rows)
            results.append((ver, rows, meta["notes"].get(ver.name, ver.note)))
        else:
            results.append((ver, [], meta["notes"].get(ver.name, f"skipped: not measured in the last run. {ver.note}")))
    wp.write_markdown(os.path.join(out, "report.md"), results, meta["total_s"], meta["quick"], meta["jobs"],
                      rev=meta["rev"], measured=meta.get("measured"))
    return 0


def options(argv):
    """The options as a dict (TABLE); raises ParamError."""
    opts, _ = params.parse(TABLE, argv)
    names = [v.name for v in verifications()]
    only = [n for n in opts["only"].split(",") if n] if opts["only"] else []
    bad = [n for n in only if n not in names]
    if bad:
        raise ParamError("only", f"unknown verification {bad[0]!r} (known: {', '.join(names)})")
    opts["only"] = set(only) or None
    opts["out"] = os.path.join(ROOT, opts["out"])
    runs = opts["runs"] or os.path.join("runs", "report" + ("_quick" if opts["quick"] else ""))
    opts["runs"] = os.path.join(ROOT, runs)
    return opts


def main(argv):
    try:
        opts = options(argv)
    except ParamError as e:
        params.fail(e)
    out, quick, jobs, only, tmp = opts["out"], opts["quick"], opts["jobs"], opts["only"], opts["runs"]
    os.makedirs(out, exist_ok=True)
    meta_path = os.path.join(out, "report_meta.json")
    if opts["render"]:
        return render(out, meta_path)
    os.makedirs(tmp, exist_ok=True)
    t0 = time.time()

    def log(r):
        e = f"{100 * r['error']:+.3f} %" if r["abs_error"] is not None else f"- ({r['status']} {r['message'][:70]})"
        print(f"[report] {time.time() - t0:6.0f} s  {r['verification']:<9} {r['knob']:<30} {r['value']:<8} "
              f"err {e:<14} wall {float(r['wall_s']):.1f} s", file=sys.stderr, flush=True)

    results = []
    meta = {"quick": quick, "jobs": jobs, "notes": {}, "times_s": {}}
    if only and os.path.exists(meta_path):
        # a partial rerun (only=...) keeps the other verifications' results, notes and provenance
        with open(meta_path) as f:
            old = json.load(f)
        meta = {**old, "quick": quick, "jobs": jobs}
        meta.setdefault("times_s", {})
        meta["measured"] = {v.name: old.get("measured", {}).get(v.name, {"rev": old.get("rev"), "jobs": old.get("jobs")})
                            for v in verifications()}
    meta.setdefault("measured", {})
    rev_now = git_rev()
    for ver in verifications():
        if only and ver.name not in only:
            continue
        tv = time.time()
        files = fingerprint_files([ver.scene])
        fp0 = sources_fingerprint(files)
        rows, note = run_verification(ver, quick, tmp, jobs, log)
        if rows and sources_fingerprint(files) != fp0:
            note = (note + " " if note else "") + ("**Warning: engine or scene sources changed while this "
                                                   "verification ran; its rows may mix two versions of the code.**")
            print(f"[report] {ver.name}: sources changed during the sweep", file=sys.stderr, flush=True)
        if any(r["abs_error"] is not None for r in rows):
            wp.write_csv(os.path.join(out, f"report_{ver.name}.csv"), rows)
            wp.plot(os.path.join(out, f"report_{ver.name}.png"), ver, rows)
        else:
            print(f"[report] {ver.name}: {note}", file=sys.stderr, flush=True)
        results.append((ver, rows, note))
        meta["notes"][ver.name] = note
        meta["times_s"][ver.name] = time.time() - tv
        meta["measured"][ver.name] = {"rev": rev_now, "jobs": jobs}
        if not rows and os.path.exists(os.path.join(out, f"report_{ver.name}.csv")):
            os.remove(os.path.join(out, f"report_{ver.name}.csv"))     # no stale rows of a skipped entry
    meta.update(total_s=sum(meta["times_s"].values()) if only else time.time() - t0, rev=rev_now)
    with open(meta_path, "w") as f:
        json.dump(meta, f, indent=1)
    if only:
        render(out, meta_path)
    else:
        wp.write_markdown(os.path.join(out, "report.md"), results, time.time() - t0, quick, jobs, rev=meta["rev"],
                          measured=meta["measured"])
    print(f"[report] wrote {os.path.join(out, 'report.md')} in {time.time() - t0:.0f} s", file=sys.stderr)
    failed = [v.name for v, rows, _ in results if not v.optional and not any(r["abs_error"] is not None for r in rows)]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
