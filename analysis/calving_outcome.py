#!/usr/bin/python3
"""Outcome of a calving run: arrest, calving, grinding or partial (issue 16's map).

    calving_outcome.py RUN [RUN ...] [out=report/calving_map.md]

RUN are output folders of ``yade_scripts/calving.py``.  For each complete run the fragments
(connected components of the intact-bond graph, analysis/fragments.py) of two snapshots are
classified: *early*, the snapshot nearest the run's ``early_time``, and *late*, the last one.  A third
stage, *mid*, is the snapshot nearest the time the run has broken half of its final broken bonds
(``MID_EVENT_FRACTION``; none where no bond broke): the issue's criteria keep ``early``.
Masses are the particles' masses (kg), so mass fractions are of the whole block.

Classes (thresholds ``THRESHOLDS``; "bergs" are the pieces of >= 10 particles besides the largest):

* ``grinding``: single particles hold more than 50 % of the mass;
* ``calving`` (issue 16's criteria): at least 5 bergs, holding at least 20 % of the mass together,
  and single particles at most 20 % of the mass;
* ``arrest``: the largest piece holds more than 90 % of the mass and there are fewer than 5 bergs;
* ``partial``: anything else (damaged: a few big pieces, or much debris without bergs).

The tests are applied in this order; they cannot overlap (calving's 20 % in bergs leaves the
largest piece at most 80 %; arrest's 90 % leaves singles at most 10 %).

Per run it reports the bonds broken by the end, the first-crack time (from the timeseries; also
after ``fracture_start`` for a settled start), the calving duration (summary.json: from the first
crack to 90 % of the final broken bonds), and per snapshot the bergs and their mass fraction, the
singles' and the largest piece's mass fractions, and Eq. 2's free exponent fitted over fragments
s >= 2 with the largest piece left out (analysis/powerlaw_fit.fit_eq2, maximum likelihood; s0 and
the number of fragments fitted are given, "–" where there are fewer than two distinct sizes).

``out``: a markdown page with one row per run (start, damping, eps_c, shear ratio, seed, classes,
numbers) and a per-cell summary (how many seeds in each late class); without it the page is
printed.  Runs that are not complete are listed as such and not classified.  Bad arguments: one
line naming the parameter, exit 2.  Imports no YADE.
"""
import math
import os
import sys
from collections import Counter, OrderedDict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import fragments, powerlaw_fit  # noqa: E402
from analysis.run_folder import RunFolder, RunFolderError, as_argument, split_argv  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "out": params.Param("out", str, "", "-", "markdown file of the map (empty: printed only)", "choice"),
}

THRESHOLDS = {
    "berg_min": 10,          # particles: a berg is a piece of at least this many particles, besides the largest
    "grinding_singles": 0.5,  # grinding: singles' mass fraction above this
    "calving_bergs": 5,      # calving: at least this many bergs ...
    "calving_berg_mass": 0.2,  # ... holding at least this mass fraction ...
    "calving_singles": 0.2,  # ... and singles at most this mass fraction
    "arrest_largest": 0.9,   # arrest: largest piece above this mass fraction, and fewer than calving_bergs bergs
}
CLASSES = ("arrest", "partial", "calving", "grinding")


def spectrum_numbers(counts, masses):
    """Numbers of one fragment spectrum: ``counts`` (particles per fragment), ``masses`` (kg per
    fragment).  Returns a dict: fragments, largest (particles), largest_fraction, bergs (pieces of
    >= berg_min particles besides the largest), berg_fraction, singles_fraction (mass fractions)."""
    c = np.asarray(counts, dtype=np.int64)
    m = np.asarray(masses, dtype=float)
    if c.size == 0 or c.shape != m.shape or m.sum() <= 0:
        raise ValueError("need one count and one positive mass per fragment")
    total = float(m.sum())
    k = int(np.argmax(m))               # the largest piece, by mass (the first of equal ones)
    others = np.ones(c.size, bool)
    others[k] = False
    berg = others & (c >= THRESHOLDS["berg_min"])
    return {"fragments": int(c.size), "largest": int(c[k]), "largest_fraction": float(m[k] / total),
            "bergs": int(berg.sum()), "berg_fraction": float(m[berg].sum() / total),
            "singles_fraction": float(m[c == 1].sum() / total)}


def classify(nums):
    """The class of a spectrum from :func:`spectrum_numbers`' numbers (see the module's text)."""
    T = THRESHOLDS
    if nums["singles_fraction"] > T["grinding_singles"]:
        return "grinding"
    if (nums["bergs"] >= T["calving_bergs"] and nums["berg_fraction"] >= T["calving_berg_mass"]
            and nums["singles_fraction"] <= T["calving_singles"]):
        return "calving"
    if nums["largest_fraction"] > T["arrest_largest"] and nums["bergs"] < T["calving_bergs"]:
        return "arrest"
    return "partial"


def free_fit(counts, masses=None):
    """Eq. 2's free fit over fragments s >= 2 with the largest piece (by mass if given) left out:
    dict tau, tau_err, s0, s0_err, n (fragments fitted), or None where it cannot be fitted."""
    if len(counts) == 0:
        return None
    try:
        f = powerlaw_fit.fit_eq2(powerlaw_fit.fit_sample(counts, masses, s_min=2), s_min=2)
    except powerlaw_fit.FIT_ERRORS:
        return None
    return {"tau": f.tau, "tau_err": f.tau_err, "s0": f.s0, "s0_err": f.s0_err, "n": f.n, "model": f.model}


def analyse_spectrum(counts, masses):
    """The spectrum's numbers, class, free fit and the pieces fitted (``sample``: pooled over seeds by the pages)."""
    nums = spectrum_numbers(counts, masses)
    nums["class"] = classify(nums)
    nums["sample"] = powerlaw_fit.fit_sample(counts, masses, s_min=2)
    nums["fit"] = free_fit(counts, masses)
    return nums


# ------------------------------------------------------------------ one run
def _start(p):
    fs = float(p.get("fracture_start", 0.0) or 0.0)
    if fs > 0:
        return f"settled ({fs:g} s, prestress {p.get('prestress')})"
    return "paper (none, live)" if p.get("prestress") == "none" else f"{p.get('prestress')} (live)"


def _damping(p, info):
    if p.get("dashpot"):
        return f"dashpot C'={p.get('contact_damping'):g}" + (f" + D={p['local_damping']:g}" if p.get("local_damping", 0) > 0 else "")
    d = p.get("local_damping", -1.0)
    if d < 0:
        return f"D={info.get('local_damping', float('nan')):.3g} (from C')"
    return f"D={d:g}"


def analyse_run(run):
    """The outcome of one complete calving RunFolder (dict)."""
    p, info = run.params, run.info
    ts = run.timeseries
    b0 = info["bonds_initial"]
    broken = b0 - ts["bonds"].to_numpy()
    t = ts["t"].to_numpy()
    fs = float(p.get("fracture_start", 0.0) or 0.0)
    out = {"path": run.path, "name": os.path.basename(os.path.normpath(run.path)), "start": _start(p),
           "damping": _damping(p, info), "eps_c": p["eps_c"], "shear": p["shear_strength_ratio"],
           "seed": p["seed"], "fracture_start": fs, "bonds_initial": int(b0), "bonds_broken": int(broken[-1]),
           "first_crack_s": float(t[np.argmax(broken > 0)]) if broken[-1] > 0 else None,
           "duration_s": run.summary.get("calving_duration_s"), "status": run.status}
    if out["first_crack_s"] is not None:
        out["first_crack_after_start_s"] = out["first_crack_s"] - fs
    if fs > 0 and "Ekin" in ts:          # how far the block had come to rest when fracture was switched on
        ek = ts["Ekin"].to_numpy()
        before = t <= fs + 1e-9
        if before.any() and ek[before].max() > 0:
            out["ekin_release_ratio"] = float(ek[np.argmin(np.abs(t - fs))] / ek[before].max())
    frs = [fragments.fragments_of(run.snapshot(k)) for k in range(len(run))]   # each snapshot read once
    seq = []
    for k, fr in enumerate(frs):          # every snapshot: the class sequence and the most berg-rich moment
        nums = spectrum_numbers(fr.counts, fr.masses)
        seq.append({"t": run.snapshot_time(k), "class": classify(nums), **nums})
    out["sequence"] = seq
    out["peak"] = max(seq, key=lambda x: (x["berg_fraction"], -x["t"]))
    for label, k in (("early", run.nearest_snapshot(p["early_time"])), ("late", len(run) - 1)):
        out[label] = {"t": run.snapshot_time(k), **analyse_spectrum(frs[k].counts, frs[k].masses)}
    t_mid = mid_event_time(t, broken)
    out["mid"] = None
    if t_mid is not None:
        k = run.nearest_snapshot(t_mid)
        out["mid"] = {"t": run.snapshot_time(k), "t_target": t_mid, **analyse_spectrum(frs[k].counts, frs[k].masses)}
    return out


MID_EVENT_FRACTION = 0.5   # the mid-event stage: where the run has broken this share of its final broken bonds
#                            (choice: "early during the calving event", Sect. 3, tied to each run's own progress
#                            instead of one clock time for runs whose events start 0.2-4 s apart)


def mid_event_time(t, broken):
    """The first time [s] of ``t`` at which ``broken`` (bonds broken so far, rising) reaches
    MID_EVENT_FRACTION of its last value; None where no bond broke."""
    broken = np.asarray(broken)
    if broken.size == 0 or broken[-1] <= 0:
        return None
    return float(np.asarray(t)[np.argmax(broken >= MID_EVENT_FRACTION * broken[-1])])


# ------------------------------------------------------------------ the page
PAPER = {                    # issue 16's target: the paper's Fig. 2 event and Fig. 3A spectrum
    "first_crack_s": 1.0,    # first cracks within a second (of fracture being live)
    "duration_s": (10.0, 20.0),  # calving duration (Sect. 3: "10-20 s")
    "tau": (1.2, 1.8),       # Eq. 2's free exponent (2D: (2D - 1)/D = 1.5) within 0.3, early and late
}


def paper_criteria(r, early="early"):
    """Issue 16's criteria for the paper's event, each as (met, value text), for one analyse_run result:
    first crack within PAPER's second of fracture being live, a calving duration in 10-20 s, at the end at
    least 5 bergs (pieces of >= 10 particles besides the largest) holding >= 20 % of the mass and single
    particles <= 20 %, and Eq. 2's free exponent within 1.5 +- 0.3 both early and late.  ``early="mid"``
    takes the mid-event stage as the early one (not met where the run has none)."""
    T, P = THRESHOLDS, PAPER
    first = r.get("first_crack_after_start_s", r["first_crack_s"])
    dur, la = r["duration_s"], r["late"]
    out = {"first crack ≤ 1 s": (first is not None and first <= P["first_crack_s"], _f(first, ".3g")),
           "duration 10-20 s": (dur is not None and P["duration_s"][0] <= dur <= P["duration_s"][1],
                                _f(dur, ".3g")),
           "≥ 5 bergs, ≥ 20 %": (la["bergs"] >= T["calving_bergs"] and la["berg_fraction"] >= T["calving_berg_mass"],
                                 f"{la['bergs']}, {la['berg_fraction']:.0%}"),
           "singles ≤ 20 %": (la["singles_fraction"] <= T["calving_singles"], f"{la['singles_fraction']:.0%}")}
    for label, stage in (("early", early), ("late", "late")):
        fit = r[stage]["fit"] if r.get(stage) else None
        ok = fit is not None and P["tau"][0] <= fit["tau"] <= P["tau"][1]
        out[f"τ {label} in 1.5 ± 0.3"] = (ok, "–" if fit is None else f"{fit['tau']:.2f} ± {_f(fit['tau_err'])}")
    return out


def _f(x, fmt=".2f"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _fit_text(fit):
    if fit is None:
        return "–"
    s0 = "∞" if not math.isfinite(fit["s0"]) else f"{fit['s0']:.3g}"
    return f"{fit['tau']:.2f} ± {_f(fit['tau_err'])} (s0 {s0}, n {fit['n']})"


def seq_text(seq):
    return " ".join(f"{x['t']:.3g}:{x['class'][0].upper()}" for x in seq)


def peak_text(x):
    return f"{x['t']:.3g} s: {x['bergs']}, {x['berg_fraction']:.0%}, {x['singles_fraction']:.0%}"


def cell_key(r):
    return (r["start"], r["damping"], r["eps_c"], r["shear"])


def sort_key(r):
    """Rows in map order: start (paper, settled, others), damping (local D rising, then dashpot), eps_c,
    shear ratio, seed."""
    start = 0 if r["start"].startswith("paper") else 1 if r["start"].startswith("settled") else 2
    dash = r["damping"].startswith("dashpot")
    d = float("inf") if dash else float(r["damping"].split("=")[1].split()[0])
    return (start, r["start"], dash, d, r["eps_c"], r["shear"], r["seed"])


def render(results, others):
    T = THRESHOLDS
    lines = ["# Outcome map of the calving block (issue 16)", "",
             "Generated by `make calving-map` (`analysis/calving_outcome.py`) from the runs of "
             "`data/calving_map.table` (`yade_scripts/calving.py`, 2D, a = 1 m, 30 m block in 20 m of water, "
             "ρ = 1000 kg/m³, E = 1e9 Pa, t_end = 20 s). Start: *paper* = stress-free lattice, fracture live from "
             "t = 0 (`prestress=none`); *settled* = the same block with bonds unbreakable until `fracture_start`; "
             "*cryostatic* = the project's default prestressed start, fracture live from t = 0.",
             "",
             f"Classes (per snapshot; bergs = pieces of ≥ {T['berg_min']} particles besides the largest; fractions "
             f"are of the mass): **grinding** singles > {T['grinding_singles']:.0%}; **calving** ≥ "
             f"{T['calving_bergs']} bergs holding ≥ {T['calving_berg_mass']:.0%} and singles ≤ "
             f"{T['calving_singles']:.0%} (issue 16); **arrest** largest > {T['arrest_largest']:.0%} and < "
             f"{T['calving_bergs']} bergs; **partial** otherwise. Early = snapshot nearest `early_time` "
             "(2 s after fracture starts), late = t_end. τ: Eq. 2's free exponent over s ≥ 2 without the largest "
             "piece (maximum likelihood, ± standard error; s0 in particles, n = fragments fitted). First crack: "
             "the first timeseries row (every 0.1 s) with a broken bond; duration: from it to 90 % of the final "
             "broken bonds. Sequence: the class at every snapshot (A arrest, P partial, C calving, G grinding); "
             "most bergs: the snapshot with the largest berg mass fraction, its bergs and singles' mass.", "",
             "| start | damping | ε_c | shear/normal | seed | class early | class late | bonds broken | first crack (s) "
             "| duration (s) | bergs late (mass) | singles late | largest late | τ early | τ late | sequence "
             "| most bergs (t: n, mass, singles) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        e, la = r["early"], r["late"]
        fc = _f(r["first_crack_s"], ".3g")
        if r["fracture_start"] > 0 and r["first_crack_s"] is not None:
            fc += f" ({r['first_crack_after_start_s']:.3g} after start)"
        lines.append(f"| {r['start']} | {r['damping']} | {r['eps_c']:g} | {r['shear']:g} | {r['seed']} | "
                     f"{e['class']} ({e['t']:.3g} s) | {la['class']} | {r['bonds_broken']}/{r['bonds_initial']} | "
                     f"{fc} | {_f(r['duration_s'], '.3g')} | {la['bergs']} ({la['berg_fraction']:.1%}) | "
                     f"{la['singles_fraction']:.1%} | {la['largest_fraction']:.1%} | {_fit_text(e['fit'])} | "
                     f"{_fit_text(la['fit'])} | {seq_text(r['sequence'])} | {peak_text(r['peak'])} |")
    cells = OrderedDict()
    for r in results:
        cells.setdefault(cell_key(r), []).append(r)
    lines += ["", "## Per cell: seeds in each class (late; early in brackets)", "",
              "| start | damping | ε_c | shear/normal | seeds | " + " | ".join(CLASSES) + " |",
              "|---|---|---|---|---|" + "---|" * len(CLASSES)]
    for (start, damp, eps, sh), rs in cells.items():
        late = Counter(r["late"]["class"] for r in rs)
        early = Counter(r["early"]["class"] for r in rs)
        lines.append(f"| {start} | {damp} | {eps:g} | {sh:g} | {','.join(str(r['seed']) for r in rs)} | "
                     + " | ".join(f"{late.get(c, 0)} ({early.get(c, 0)})" for c in CLASSES) + " |")
    settled = [r for r in results if "ekin_release_ratio" in r]
    if settled:
        lines += ["", "Settled starts, kinetic energy when fracture was switched on, as a fraction of its peak "
                  "before: " + ", ".join(f"{r['name']} {r['ekin_release_ratio']:.2g}" for r in settled) + "."]
    calving = [r for r in results if any(x["class"] == "calving" for x in r["sequence"])]
    lines += ["", f"Runs classified calving at any snapshot: {len(calving)} of {len(results)}"
              + (": " + ", ".join(r["name"] for r in calving) if calving else ".")]
    if others:
        lines += ["", "Not classified (not complete): " + ", ".join(f"{n} ({s})" for n, s in others) + "."]
    return "\n".join(lines) + "\n"


def check_runs(paths):
    """(complete RunFolders, [(name, status)] of the others); ParamError ('RUN') for a path that
    holds no calving run."""
    if not paths:
        raise params.ParamError("RUN", "give at least one calving run folder")
    runs, others = [], []
    for path in paths:
        run = RunFolder(path)
        with as_argument("RUN"):
            if not os.path.isdir(path) or not run.is_run():
                raise RunFolderError(f"{path} is not a run folder")
            if run.manifest.get("scene") not in (None, "calving"):
                raise RunFolderError(f"run {path} is not a calving run ({run.manifest.get('scene')})")
            if not run.complete or not run.has_summary():
                others.append((os.path.basename(os.path.normpath(path)), run.status))
                continue
            if len(run) == 0:
                raise RunFolderError(f"run {path} has no snapshots")
        runs.append(run)
    return runs, others


def main(argv):
    paths, words = split_argv(argv)
    try:
        kw, _ = params.parse(PARAMS, words)
        runs, others = check_runs(paths)
        with as_argument("RUN"):
            results = sorted((analyse_run(r) for r in runs), key=sort_key)
    except params.ParamError as e:
        params.fail(e)
    page = render(results, others)
    if kw["out"]:
        d = os.path.dirname(kw["out"])
        if d:
            os.makedirs(d, exist_ok=True)
        with open(kw["out"], "w") as f:
            f.write(page)
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
