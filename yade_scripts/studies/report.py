"""Error against run time: work-precision report of every verification with an outside reference.

    /usr/bin/python3 -m yade_scripts.studies.report [out=report] [quick=1] [only=modulus,draft] [jobs=1] [render=1]
                                                                                       (make report)

For each verification a base case is run, then each knob is swept on its own
around it (the others stay at the base): the time step as a fraction of the
stable limit (``dt_safety``), the particle diameter ``a`` (resolution), the
engine period K where the scene has an engine (``melt_period``,
``water_period``), the softening of ice for creep (``A_sim``), the run length or
the loading rate where the measurement depends on them, and the OpenMP threads
(1, 2).  Every run's error is measured against the outside reference
(|relative error|) and its cost is the wall time in its manifest.  Written to
``out``:

* ``report.md`` -- one work-precision plot per verification, the table of all runs,
  and the recommended settings: the cheapest measured setting whose error
  (plus its statistical uncertainty, where the scene reports one) is within 1 %,
  5 % and 20 % -- "not reached" where no measured run is;
* ``report_<verification>.png`` (error on log y, wall time on log x, one curve per
  knob) and ``report_<verification>.csv`` (the rows behind the plot);
* ``report_meta.json`` (notes, total time, git revision): ``render=1`` rebuilds the
  plots and report.md from the CSVs and this file without running anything.

Runs go to ``runs/report/<verification>/<knob>_<value>``, one process at a time by
default: the wall time is the quantity measured, and concurrent runs on a 2-core
machine would distort it (``jobs=2`` runs two at a time; threads > 1 cases always
run alone, after the others).  ``quick=1`` sweeps two values per knob on cheap
bases, 2-thread runs only for the modulus and no optional entries (a smoke run of
about 3 min).  ``only=NAME,...`` reruns those verifications and keeps the others' CSVs.

Verifications whose scene or headline number does not exist yet (the continuum
spreading comparison, the fragment-size exponent of a calving run) are checked
with one short run and skipped with a note saying what is missing.
"""
import csv
import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from .regress import lookup

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PY = "/usr/bin/python3"
TARGETS = (0.01, 0.05, 0.20)
ERR_FLOOR = 1e-6          # errors below this are drawn at this value on the log axis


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
    sys.path.insert(0, ROOT)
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
SPREAD_A, SPREAD_T_END = 2.4e-19, 950.0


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
        [spreading_t_end(), "out_years=[0,3]"], spreading_error,
        [dt_knob((0.3, 0.6)), a_knob([2.0, 3.0], base=3.0),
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


def _scene_table(scene):
    path = os.path.join(ROOT, "yade_scripts", scene + ".py")
    spec = importlib.util.spec_from_file_location(f"_report_scene_{scene}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.TABLE


def stable_limit(scene, words):
    """The guard's stable dt for these words (pure numpy, as the scene computes it before YADE starts)."""
    from . import params, scene as sc
    key = (scene, tuple(w for w in words if w.split("=")[0] not in ("t_end", "melt_period", "record_every", "dt_safety", "threads")))
    if key not in _LIMITS:
        vals, _ = params.parse(_scene_table(scene), list(key[1]))
        _LIMITS[key] = sc.Setup(vals).dt_limit
    return _LIMITS[key]


def glen_pass(words):
    """melt_period keeping the base case's melt-pass interval (scaled with 1/lambda) for these words."""
    kv = dict(w.split("=", 1) for w in words)
    A = float(kv.get("A", GLEN_A))
    base_dt = 0.3 * stable_limit("glen_creep", glen_words())
    dt = float(kv.get("dt_safety", 0.3)) * stable_limit("glen_creep", words)
    T = GLEN_K0 * base_dt * glen_lambda(GLEN_A) / glen_lambda(A)
    return max(1, int(round(T / dt)))


def run_scene(scene, out, words, threads=1):
    """Run one scene headless; return (exit status, manifest or None, summary or None, last stderr line)."""
    env = dict(os.environ, CI="1", OMP_NUM_THREADS=str(threads), MPLBACKEND="Agg")
    p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", scene + ".py"), f"out={out}", *words],
                       capture_output=True, text=True, env=env, cwd=ROOT)
    err = [ln for ln in p.stderr.strip().splitlines() if ln.strip()]
    man = summ = None
    if os.path.exists(os.path.join(out, "manifest.json")):
        with open(os.path.join(out, "manifest.json")) as f:
            man = json.load(f)
    if p.returncode == 0 and os.path.exists(os.path.join(out, "summary.json")):
        with open(os.path.join(out, "summary.json")) as f:
            summ = json.load(f)
    return p.returncode, man, summ, (err[-1] if err else "")


def plan(ver, quick):
    """(knob name, value, words, is_base) for every run of a verification; the base once."""
    base = ver.quick_base if (quick and ver.quick_base) else ver.base
    runs = [("base", None, list(base), True)]
    for k in ver.knobs:
        for val in (k.quick if quick else k.values):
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
    knob, val, words, is_base = item
    out = os.path.join(tmp, ver.name, "base" if is_base else slug(f"{knob.split(' (')[0]}_{val:g}"))
    threads = int(dict(w.split("=", 1) for w in words).get("threads", 1))
    t0 = time.time()
    rc, man, summ, msg = run_scene(ver.scene, out, words, threads)
    row = {"verification": ver.name, "knob": knob, "value": "" if val is None else f"{val:g}",
           "words": " ".join(words), "exit": rc, "status": (man or {}).get("status", "none"),
           "wall_s": (man or {}).get("wall_s", round(time.time() - t0, 3)),
           "dt": (man or {}).get("dt"), "dt_over_limit": None, "steps": (man or {}).get("steps"),
           "particles": ((man or {}).get("info") or {}).get("particles"),
           "error": None, "abs_error": None, "sigma": None, "message": "" if rc == 0 else msg}
    if man and man.get("dt") and man.get("dt_limit"):
        row["dt_over_limit"] = man["dt"] / man["dt_limit"]
    if rc == 0 and summ is not None and row["status"] == "complete":
        try:
            e, s = ver.error(summ, man)
            if math.isfinite(e):
                row.update(error=e, abs_error=abs(e), sigma=s)
        except (KeyError, TypeError, ValueError, ZeroDivisionError) as ex:
            row["message"] = f"no headline number: {ex!r}"
    return row


def sources_fingerprint():
    """md5 over the engines and scenes the runs execute (the tree may change while a report runs)."""
    import glob
    import hashlib
    h = hashlib.md5()
    for f in sorted(glob.glob(os.path.join(ROOT, "engines", "*.py")) + glob.glob(os.path.join(ROOT, "yade_scripts",
                                                                                               "*.py"))):
        if os.path.basename(f) == "report.py":
            continue
        with open(f, "rb") as fh:
            h.update(f.encode() + fh.read())
    return h.hexdigest()[:12]


def run_verification(ver, quick, tmp, jobs, log):
    if ver.optional and quick:
        return [], "skipped in quick mode (optional entry: the full report checks whether it can run)."
    if ver.requires and not os.path.exists(os.path.join(ROOT, ver.requires)):
        return [], f"skipped: `{ver.requires}` does not exist yet. {ver.note}"
    if not os.path.exists(os.path.join(ROOT, "yade_scripts", ver.scene + ".py")):
        return [], f"skipped: scene `yade_scripts/{ver.scene}.py` does not exist yet."
    items = plan(ver, quick)
    # the base first: if its headline number is missing (optional entries) the sweep is not run
    base = measure(ver, items[0], tmp)
    log(base)
    if base["abs_error"] is None:
        why = base["message"] or f"exit {base['exit']}"
        if ver.optional:
            return [base], f"skipped: the base run gave no error ({why}). {ver.note}"
        return [base], f"base run failed: {why}"
    alone = [it for it in items[1:] if "threads=" in " ".join(it[2]) and "threads=1" not in it[2]]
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


# ------------------------------------------------------------------ analysis (pure functions)
def conservative_error(row):
    """|error| plus its 1-sigma uncertainty where the scene reports one (None if no error)."""
    if row.get("abs_error") in (None, ""):
        return None
    e = float(row["abs_error"])
    s = row.get("sigma")
    if s not in (None, "") and math.isfinite(float(s)):
        e += abs(float(s))
    return e


def recommend(rows, targets=TARGETS):
    """For each target error: the cheapest measured row (least wall time) whose conservative error is
    within it, or None ("not reached")."""
    out = {}
    ok = [r for r in rows if conservative_error(r) is not None and r.get("wall_s") not in (None, "")]
    for t in targets:
        cand = [r for r in ok if conservative_error(r) <= t]
        out[t] = min(cand, key=lambda r: float(r["wall_s"])) if cand else None
    return out


def trend(rows, knob):
    """Errors along a knob's sweep ordered by value (base included), for the 'surprises' notes."""
    base = [r for r in rows if r["knob"] == "base"]
    pts = [r for r in rows if r["knob"] == knob] + base
    return pts


COLS = ["verification", "knob", "value", "words", "exit", "status", "wall_s", "dt", "dt_over_limit", "steps",
        "particles", "error", "abs_error", "sigma", "message"]


def read_csv(path):
    """Rows written by write_csv, with numbers back as numbers (empty = None)."""
    num = ("wall_s", "dt", "dt_over_limit", "error", "abs_error", "sigma")
    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            for k in num:
                r[k] = float(r[k]) if r.get(k) not in (None, "") else None
            for k in ("exit", "steps", "particles"):
                r[k] = int(float(r[k])) if r.get(k) not in (None, "") else None
            rows.append(r)
    return rows


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def plot(path, ver, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 5))
    base = [r for r in rows if r["knob"] == "base" and r["abs_error"] is not None]
    knobs = []
    for r in rows:
        if r["knob"] != "base" and r["knob"] not in knobs:
            knobs.append(r["knob"])
    bval = {k.name: k.base for k in ver.knobs}
    for i, kn in enumerate(knobs):
        pts = [(float(r["value"]), r) for r in rows if r["knob"] == kn and r["abs_error"] is not None]
        pts += [(bval[kn], b) for b in base if kn in bval]
        pts.sort(key=lambda p: p[0])
        if not pts:
            continue
        x = [float(r["wall_s"]) for _, r in pts]
        y = [max(ERR_FLOOR, r["abs_error"]) for _, r in pts]
        ln, = ax.plot(x, y, "o-", color=f"C{i}", label=kn, ms=5)
        for val, r in pts:
            if r["knob"] == "base":
                continue
            ax.annotate(f"{val:g}", (float(r["wall_s"]), max(ERR_FLOOR, r["abs_error"])), fontsize=7,
                        color=ln.get_color(), xytext=(3, 3), textcoords="offset points")
            if r.get("sigma") not in (None, ""):
                ax.errorbar([float(r["wall_s"])], [max(ERR_FLOOR, r["abs_error"])], yerr=[[0], [abs(r["sigma"])]],
                            color=ln.get_color(), capsize=2, lw=0.8)
    for b in base:
        ax.plot([float(b["wall_s"])], [max(ERR_FLOOR, b["abs_error"])], "k*", ms=13, zorder=5, label="base case")
    for t in TARGETS:
        ax.axhline(t, color="0.6", ls=":", lw=0.8)
        ax.text(0.0, t, f" {100 * t:g} %", transform=ax.get_yaxis_transform(),
                fontsize=7, color="0.4", va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run (s, one process)")
    ax.set_ylabel("|relative error| against the reference")
    ax.set_title(ver.title, fontsize=10)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt_err(r):
    if r.get("error") is None:
        return "–"
    s = f"{100 * r['error']:+.2f} %"
    if r.get("sigma") not in (None, ""):
        s += f" ± {100 * abs(r['sigma']):.2f}"
    return s


def setting_text(r, base_words):
    if r["knob"] == "base":
        return "base case"
    diff = [w for w in r["words"].split() if w not in base_words]
    return f"{r['knob']} = {r['value']} (`{' '.join(diff)}`)"


def notes_for(ver, rows):
    """Plain-language observations: refinements that do not reduce the error, failures."""
    out = []
    base = [r for r in rows if r["knob"] == "base"]
    if not base or base[0]["abs_error"] is None:
        return out
    b = base[0]
    bv = {k.name: k.base for k in ver.knobs}
    for kn in dict.fromkeys(r["knob"] for r in rows if r["knob"] not in ("base", "threads")):
        if kn not in bv:
            continue
        bval = bv[kn]
        pts = sorted([(float(r["value"]), r) for r in rows if r["knob"] == kn] + [(bval, b)], key=lambda p: p[0])
        bad = [(v, r) for v, r in pts if r["abs_error"] is None]
        for v, r in bad:
            out.append(f"{kn} = {v:g}: no error measured ({r['status']}, exit {r['exit']}: {r['message'][:100]})")
        good = [(v, r) for v, r in pts if r["abs_error"] is not None]
        if len(good) < 3 or kn == "threads":
            continue
        for v, r in good:
            if r["abs_error"] > max(5 * b["abs_error"], 0.01) and r is not b:
                out.append(f"{kn} = {v:g}: error {100 * r['error']:+.3g} %, {r['abs_error'] / max(b['abs_error'], ERR_FLOOR):.0f}"
                           f" times the base case's ({100 * b['error']:+.3g} %)")
        # along the sweep in the direction of refinement (towards the dearer end; single wall times are noisy)
        by_cost = good if float(good[-1][1]["wall_s"]) >= float(good[0][1]["wall_s"]) else good[::-1]
        rises = [(v0, v1) for (v0, r0), (v1, r1) in zip(by_cost, by_cost[1:])
                 if r1["abs_error"] > 1.5 * r0["abs_error"] and r1["abs_error"] > 0.002]
        if rises:
            out.append(f"{kn}: the error does not fall monotonically with refinement: it grows from "
                       f"{rises[0][0]:g} to the finer/dearer {rises[0][1]:g}" + (f" (and {len(rises) - 1} more such step{'s' if len(rises) > 2 else ''})"
                                             if len(rises) > 1 else ""))
        errs = [r["abs_error"] for _, r in good]
        walls = [float(r["wall_s"]) for _, r in good]
        # "refinement" = the more expensive end of the sweep
        cheap, dear = (good[0], good[-1]) if walls[0] < walls[-1] else (good[-1], good[0])
        spread = max(errs) / max(min(errs), ERR_FLOOR)
        if dear[1]["abs_error"] >= 0.8 * cheap[1]["abs_error"]:
            out.append(f"{kn}: the most expensive setting ({dear[0]:g}) is not more accurate than the cheapest "
                       f"({cheap[0]:g}): {100 * dear[1]['abs_error']:.2g} % vs {100 * cheap[1]['abs_error']:.2g} %"
                       + (" (within a factor 2 across the sweep: this knob does not control the error here)"
                          if spread < 2 else ""))
    th = [r for r in rows if r["knob"] == "threads" and r["abs_error"] is not None]
    for r in th:
        same = r["error"] == b["error"]
        out.append(f"threads = {r['value']}: wall {float(r['wall_s']):.1f} s vs {float(b['wall_s']):.1f} s on one "
                   f"thread ({float(r['wall_s']) / float(b['wall_s']):.1f}x); error "
                   + ("bitwise identical" if same else
                      f"not identical (differs by {abs(r['error'] - b['error']):.2g}: multi-threaded runs are not "
                      "deterministic)"))
    return out


def git_rev():
    from engines.run.runner import git_revision
    try:
        return git_revision(ROOT)
    except Exception:          # no git: the report still stands
        return "unknown"


def provenance(measured, names, rev, jobs):
    """Group the entries ``names`` by the (git revision, jobs) they were measured with;
    entries without a record take the report's own ``rev`` and ``jobs``."""
    groups = {}
    for n in names:
        e = (measured or {}).get(n, {})
        groups.setdefault((e.get("rev", rev), e.get("jobs", jobs)), []).append(n)
    return groups


def at_a_time(jobs):
    return f"{jobs} run{'s' if (jobs or 1) > 1 else ''} at a time"


def write_markdown(path, results, total_s, quick, jobs, rev=None, measured=None):
    groups = provenance(measured, [v.name for v, rows, _ in results if rows], rev, jobs)
    if len(groups) > 1:
        # a partial rerun (only=...): say which entries were measured when
        how = "; ".join(f"{', '.join(ns)}: git {r}, {at_a_time(j)}" for (r, j), ns in groups.items())
        runs_text, rev = f"entries measured in more than one run ({how}). ", None
    else:
        (rev, j), = groups or {(rev, jobs): []}
        runs_text = f"{at_a_time(j)} on this machine. "
    L = ["# Error against run time", "",
         f"Generated by `make report` (engines/report.py){' in quick mode (quick=1: a smoke run)' if quick else ''}; "
         f"{total_s / 60:.1f} min of sweeps in all, " + runs_text +
         "Each verification has a base case (black star); each knob is then varied alone. Error: |relative error| "
         "of the headline number against the outside reference; cost: the run's wall time from its manifest "
         "(one process; the machine is shared, so absolute times drift by tens of per cent -- compare within one "
         "report). Every plot's data is in the CSV next to it; the runs are in `runs/report/`."
         + (f" Code: git {rev}." if rev else ""), "",
         "Mass or density scaling: the project offers none (engines/params.py has no such parameter; `rho` is "
         "the physical density and the stable dt follows from it), so it is not a knob here. The speed-up of creep "
         "is A_sim (the softening of ice).", ""]
    L += ["## Recommended settings", "",
          "The cheapest measured setting whose error is within the target (for Glen's law: |error| + its 1-sigma "
          "statistical uncertainty). Only measured settings are offered: a combination of knobs was not run. "
          "\"not reached\" means no measured run met the target. A recommendation is one measured run: where the "
          "error is not controlled by the knob that was changed (see each section's observations), a cheap "
          "setting can meet a target by coincidence -- read it with the plot.", "",
          "| verification | target | setting | error | wall (s) |", "|---|---|---|---|---|"]
    for ver, rows, note in results:
        if not rows or all(r["abs_error"] is None for r in rows):
            L.append(f"| {ver.name} | – | {note.split('.')[0]} | – | – |")
            continue
        rec = recommend(rows)
        bw = set(rows[0]["words"].split())
        for t in TARGETS:
            r = rec[t]
            if r is None:
                L.append(f"| {ver.name} | {100 * t:g} % | not reached | – | – |")
            else:
                L.append(f"| {ver.name} | {100 * t:g} % | {setting_text(r, bw)} | {fmt_err(r)} | "
                         f"{float(r['wall_s']):.1f} |")
    L.append("")
    for ver, rows, note in results:
        L += [f"## {ver.title}", "", f"Scene `yade_scripts/{ver.scene}.py`; reference: {ver.reference}.", ""]
        if not rows or all(r["abs_error"] is None for r in rows):
            L += [f"**{note}**", ""]
            continue
        L += [f"Base case: `{rows[0]['words']}`." + (f" {note}" if note else ""), "",
              f"![{ver.name}](report_{ver.name}.png)", "", f"Data: [report_{ver.name}.csv](report_{ver.name}.csv)", "",
              "| knob | value | error | dt/limit | steps | particles | wall (s) |", "|---|---|---|---|---|---|---|"]
        for r in rows:
            d = f"{r['dt_over_limit']:.2f}" if r.get("dt_over_limit") else "–"
            val = "(base)" if r["knob"] == "base" else r["value"]
            err = fmt_err(r) if r["abs_error"] is not None else f"– ({r['status']}: {r['message'][:60]})"
            L.append(f"| {r['knob']} | {val} | {err} | {d} | {r['steps'] or '–'} | {r['particles'] or '–'} | "
                     f"{float(r['wall_s']):.1f} |")
        obs = notes_for(ver, rows)
        if obs:
            L += ["", "Observations (computed from the table):", ""] + [f"- {o}" for o in obs]
        L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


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
            rows = read_csv(path)
            plot(os.path.join(out, f"report_{ver.name}.png"), ver, rows)
            results.append((ver, rows, meta["notes"].get(ver.name, ver.note)))
        else:
            results.append((ver, [], meta["notes"].get(ver.name, f"skipped: not measured in the last run. {ver.note}")))
    write_markdown(os.path.join(out, "report.md"), results, meta["total_s"], meta["quick"], meta["jobs"],
                   rev=meta["rev"], measured=meta.get("measured"))
    return 0


def main(argv):
    opts = dict(a.split("=", 1) for a in argv)
    out = opts.get("out", os.path.join(ROOT, "report"))
    quick = opts.get("quick", "0") == "1"
    jobs = int(opts.get("jobs", 1))
    only = set(opts["only"].split(",")) if opts.get("only") else None
    tmp = opts.get("runs", os.path.join(ROOT, "runs", "report" + ("_quick" if quick else "")))
    os.makedirs(out, exist_ok=True)
    os.makedirs(tmp, exist_ok=True)
    t0 = time.time()

    def log(r):
        e = f"{100 * r['error']:+.3f} %" if r["abs_error"] is not None else f"- ({r['status']} {r['message'][:70]})"
        print(f"[report] {time.time() - t0:6.0f} s  {r['verification']:<9} {r['knob']:<30} {r['value']:<8} "
              f"err {e:<14} wall {float(r['wall_s']):.1f} s", file=sys.stderr, flush=True)

    results = []
    meta_path = os.path.join(out, "report_meta.json")
    if opts.get("render") == "1":
        return render(out, meta_path)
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
        fp0 = sources_fingerprint()
        rows, note = run_verification(ver, quick, tmp, jobs, log)
        if rows and sources_fingerprint() != fp0:
            note = (note + " " if note else "") + ("**Warning: engine or scene sources changed while this "
                                                   "verification ran; its rows may mix two versions of the code.**")
            print(f"[report] {ver.name}: sources changed during the sweep", file=sys.stderr, flush=True)
        if any(r["abs_error"] is not None for r in rows):
            write_csv(os.path.join(out, f"report_{ver.name}.csv"), rows)
            plot(os.path.join(out, f"report_{ver.name}.png"), ver, rows)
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
        write_markdown(os.path.join(out, "report.md"), results, time.time() - t0, quick, jobs, rev=meta["rev"],
                       measured=meta["measured"])
    print(f"[report] wrote {os.path.join(out, 'report.md')} in {time.time() - t0:.0f} s", file=sys.stderr)
    failed = [v.name for v, rows, _ in results if not v.optional and not any(r["abs_error"] is not None for r in rows)]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
