"""The measured results page, the README's status block and the parameter page, from the outputs
of ``make figures`` (and of ``make stability`` / ``make report`` where they exist).  No YADE.

    /usr/bin/python3 analysis/results_page.py [runs=runs] [report=report] [out=report/results.md]
                                               [readme=README.md] [params=docs/parameters.md]

Reads (a missing study is reported as "not run", never guessed):

* ``RUNS/verify/{static,pull,cantilever,vibration}/summary.json``: modulus, failure strain,
  cantilever deflection, energy drift;
* ``RUNS/glen/fit.json``: Glen n and A error (2D, 3D);
* ``RUNS/creep_k/k_study.csv``: strain-rate error against the melt period K;
* ``RUNS/calving/fits.md`` (pooled fits) and ``RUNS/calving/seed*/summary.json``: fragment-size
  exponents early and late, calving duration, share of single-particle fragments;
* ``RUNS/fig4/fig4_compare.csv``: particle block against the full-Stokes FEM at 0, 3, 5, 7 yr;
* ``RUNS/make_figures.json`` (written by ``make figures``): its wall time, slots and cores;
* ``RUNS/slope/*/summary.json`` and ``manifest.json`` (and ``RUNS/slope/sweep.json`` for the
  surge-debris exponent of Fig. 3B): classes, critical anchored-fraction bracket, surge speed;
* ``REPORT/stability.csv`` and ``REPORT/report_*.csv`` (+ ``report_meta.json``) if present;
* ``REPORT/calving_changes.json`` (``make calving-changes``), ``REPORT/calving_contacts.json``
  (``make calving-contacts``), ``REPORT/calving_robust.json`` (``make calving-robust``),
  ``REPORT/calving_disorder.json`` (``make calving-disorder``), ``REPORT/calving_strength.json``
  (``make calving-strength``), ``REPORT/calving_overhang.json`` (``make calving-overhang``), ``REPORT/weertman_slab.json``
  (``make weertman``), ``REPORT/spreading_shapes.json`` (``make spreading-shapes``) and
  ``REPORT/surge_study.json`` (``make surge-study``) if present;
* every ``manifest.json`` under RUNS, for the status of each run and the git revision it ran at.

Writes ``out`` (the results page), the block between ``<!-- status:begin -->`` and
``<!-- status:end -->`` of ``readme``, and ``params`` (every parameter of
``engines.run.params``, by group, with each scene's changed defaults).  ``-`` skips an output;
``params=docs/parameters.md runs=- out=- readme=-`` needs no runs.  Bad input: one line, exit 2.
"""
import ast
import csv
import glob
import json
import os
import re
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from analysis import calving_outcome, powerlaw_fit  # noqa: E402
from analysis.calving_changes import change_text  # noqa: E402
from analysis.run_folder import RunFolder  # noqa: E402
from engines.model import paper  # noqa: E402
from engines.run import params as P  # noqa: E402

BEGIN, END = "<!-- status:begin -->", "<!-- status:end -->"
# the README's table of issue 16's full model (optional: a README without it keeps only the status block)
MODEL_BEGIN, MODEL_END = "<!-- calving-model:begin -->", "<!-- calving-model:end -->"
HIDEM_RULE = "HiDEM's rule"          # calving_changes.change_text's words for fracture_rule=hidem
FULL_MODEL_DAMPING = "dashpot"       # and the start of its damping's name under dashpot=1 without local damping
# the README's table of the overhang cell across eps_c (YADE's rule with the shear criterion, D from C', a = 1 m)
EPS_BEGIN, EPS_END = "<!-- calving-eps:begin -->", "<!-- calving-eps:end -->"
EPS_CELL, EPS_DAMPING = "bed drop 15 m, 10 m deeper, block 60 m long", "D=0.258 (from C')"
# the paper's values (Åström et al. 2013) that a measured number is compared with
PAPER_TAU_CALVING = paper.tau_calving(2)        # the paper's values: engines/model/paper.py
PAPER_TAU_SURGE = paper.TAU_SURGE
PAPER_SURGE_M_PER_DAY = paper.SURGE_M_PER_DAY
PAPER_CALVING_S = tuple(int(x) for x in paper.CALVING_DURATION_S)
GLEN_N = 3.0

TABLE = {
    "runs": P.Param("runs", str, "runs", "-", "folder of make figures' run folders ('-': none)", "choice"),
    "report": P.Param("report", str, "report", "-", "folder of make stability / make report outputs ('-': none)",
                      "choice"),
    "out": P.Param("out", str, "report/results.md", "-", "results page to write ('-': skip)", "choice"),
    "readme": P.Param("readme", str, "README.md", "-", "README whose status block is rewritten ('-': skip)",
                      "choice"),
    "params": P.Param("params", str, "-", "-", "parameter page to write, e.g. docs/parameters.md ('-': skip)",
                      "choice"),
}


class BadInput(Exception):
    pass


# ------------------------------------------------------------------ reading
def read_json(path):
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise BadInput(f"{path}: not readable JSON ({e})") from None


def read_csv(path):
    if not os.path.exists(path):
        return None
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except (OSError, csv.Error) as e:
        raise BadInput(f"{path}: not a readable CSV ({e})") from None


def num(row, key, path="?"):
    try:
        return float(row[key])
    except (KeyError, TypeError, ValueError):
        raise BadInput(f"{path}: no number in column/key '{key}'") from None


def short_rev(rev):
    if not rev:
        return "unknown"
    dirty = rev.endswith("+dirty")
    return rev[:7] + ("+dirty" if dirty else "")


FIGURE_STUDIES = ("verify", "glen", "creep_k", "calving", "fig4", "slope")   # the folders make figures writes


class Runs:
    """Every manifest of the figure runs (FIGURE_STUDIES) under the runs folder: status and revision per study."""

    def __init__(self, root):
        self.root = root
        self.man = {}
        if root:
            for p in sorted(q for study in FIGURE_STUDIES
                            for q in glob.glob(os.path.join(root, study, "**", "manifest.json"), recursive=True)):
                m = read_json(p)
                if not isinstance(m, dict):
                    raise BadInput(f"{p}: not a run manifest")
                self.man[os.path.relpath(os.path.dirname(p), root)] = m

    def study(self, prefix):
        return {k: m for k, m in self.man.items() if k == prefix or k.startswith(prefix + os.sep)}

    def state(self, prefix):
        ms = self.study(prefix)
        if not ms:
            return "not run"
        done = sum(m.get("status") == "complete" for m in ms.values())
        return f"{done}/{len(ms)} complete"

    def revs(self, prefix):
        revs = {}
        for m in self.study(prefix).values():
            r = short_rev(m.get("git_revision"))
            revs[r] = revs.get(r, 0) + 1
        return ", ".join(f"{r} ({n})" for r, n in sorted(revs.items())) or "–"

    def wall(self):
        return sum(float(m.get("wall_s") or 0) for m in self.man.values())

    def path(self, *parts):
        return os.path.join(self.root, *parts) if self.root else None

    def figures_timing(self):
        """The last make figures' wall time in words, from RUNS/make_figures.json (written by the Makefile),
        with how many of the figure runs it made (their manifests written between its start and end); None
        without the file."""
        p = self.path("make_figures.json")
        if not p or not os.path.exists(p):
            return None
        t = read_json(p)
        try:
            start, end, jobs, cores = (float(t[k]) for k in ("start", "end", "jobs", "cores"))
        except (KeyError, TypeError, ValueError):
            raise BadInput(f"{p}: needs numbers start, end, jobs, cores") from None
        mine = {k for k in self.man
                if start - 1 <= os.path.getmtime(os.path.join(self.root, k, "manifest.json")) <= end + 1}
        day = time.strftime("%Y-%m-%d", time.gmtime(end))
        # the core time of the runs it made only: a run made since, elsewhere or beside other work, is not its cost
        per = sorted(((sum(float(m.get("wall_s") or 0) for k, m in self.study(st).items() if k in mine), st)
                      for st in FIGURE_STUDIES), reverse=True)
        core = sum(w for w, _ in per)
        busy = core / ((end - start) * cores) if end > start and cores > 0 else float("nan")
        whose = ("The runs' own wall times" if len(mine) == len(self.man)
                 else f"The own wall times of the {len(mine)} runs it made")
        return (f"The last `make figures` took {(end - start) / 60:.1f} min wall on {cores:g} cores, {jobs:g} runs at "
                f"a time ({day}), and made {len(mine)} of these {len(self.man)} runs. {whose} sum to "
                f"{core / 60:.1f} core-min (" + ", ".join(f"{st} {w / 60:.1f}" for w, st in per if w > 0)
                + f"), the cores busy {100 * busy:.0f} % of the time.")


# ------------------------------------------------------------------ formatting
def pct(x, digits=1):
    return f"{100 * x:+.{digits}f} %"


def pm(v, e, digits=2):
    return f"{v:.{digits}f} ± {e:.{digits}f}"


def sigmas(v, e, ref):
    return abs(v - ref) / e if e and e > 0 else float("inf")


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


# ------------------------------------------------------------------ studies
# Each returns (section markdown, status rows [stage, headline, paper, state]); None when not run.
def verification(R):
    pre = "verify"
    s = {k: read_json(R.path(pre, k, "summary.json")) if R.root else None
         for k in ("static", "pull", "cantilever", "vibration")}
    if not any(s.values()):
        return None
    rows, head = [], []
    if s["static"]:
        e = num(s["static"], "E_rel_error", "verify/static")
        nu = s["static"].get("nu_xz")
        nu_p = (s["static"].get("nu_lattice_predicted") or {}).get("nu_xz")
        rows.append(["Young's modulus, 2D bar (`tension.py load=static`)", "E = 1e9 Pa", pct(e)])
        if nu is not None:
            rows.append(["Poisson ratio ν_xz", f"{nu_p:.3f} (closed form)" if nu_p else "–", f"{nu:.3f}"])
        head.append(f"modulus {pct(e)}")
    if s["pull"]:
        e = num(s["pull"], "eps_fail_rel_error", "verify/pull")
        rows.append(["failure strain, 2D bar (`tension.py load=pull`)",
                     f"ε_c = {s['pull'].get('eps_c_target', float('nan')):g}", pct(e)])
        head.append(f"failure strain {pct(e)}")
    if s["cantilever"]:
        eb = num(s["cantilever"], "rel_error_eb", "verify/cantilever")
        ti = num(s["cantilever"], "rel_error_timoshenko", "verify/cantilever")
        rows.append(["cantilever tip deflection (`cantilever.py`)", "Euler–Bernoulli / Timoshenko",
                     f"{pct(eb)} / {pct(ti)}"])
        head.append(f"cantilever {pct(eb)} (Euler–Bernoulli)")
    if s["vibration"]:
        d = num(s["vibration"], "rel_drift", "verify/vibration")
        o = num(s["vibration"], "max_rel_oscillation", "verify/vibration")
        rows.append(["undamped vibration (`vibration.py`)", "energy conserved",
                     f"drift {d:.1e}; largest excursion {100 * o:.1f} % of the start"])
        head.append(f"energy drift {d:.1e}")
    md = ["## Elastic-brittle verification (`make verification`)", "",
          table(["check", "reference", "measured"], rows), "",
          f"Runs: `runs/verify/` ({R.state(pre)}; revision {R.revs(pre)})."]
    status = [["elastic-brittle verification", ", ".join(head), "– (E, ε_c, beam theory)", R.state(pre)]]
    return "\n".join(md), status


def glen(R):
    fit = read_json(R.path("glen", "fit.json")) if R.root else None
    if not fit:
        return None
    rows, head, ok = [], [], []
    for d in ("2d", "3d"):
        if d not in fit:
            continue
        f = fit[d]
        n, ne = num(f, "n", "glen/fit.json"), num(f, "n_err", "glen/fit.json")
        a = num(f, "A_rel_error", "glen/fit.json")
        rows.append([d.upper(), f.get("points", "–"), pm(n, ne), f"{GLEN_N:g}", f"{sigmas(n, ne, GLEN_N):.1f}",
                     pct(a), f"{f.get('c_measured', float('nan')):.2f}"])
        head.append(f"{d.upper()} n = {pm(n, ne)}, A {pct(a)}")
        ok.append(sigmas(n, ne, GLEN_N))
    md = ["## Glen's law (`make glen`)", "",
          "Uniaxial compression at five stresses, calibrated creep mode; n and A fitted to the steady rates.", "",
          table(["dim", "stresses", "n", "Glen", "distance from 3 (σ)", "A error (vs requested)",
                 "lattice constant c measured"], rows), "",
          f"Runs: `runs/glen/` ({R.state('glen')}; revision {R.revs('glen')}); fit `runs/glen/fit.json`."]
    state = R.state("glen") + (f"; n within {max(ok):.1f} σ of 3" if ok else "")
    return "\n".join(md), [["creep: Glen's law", "; ".join(head), "n = 3", state]]


def scene_default(R, name, run):
    """The value of parameter ``name`` in the manifest of run folder ``run`` (parts under R's root) when the
    run took the scene's default, else None: a scene default read from a run, not restated here."""
    m = read_json(R.path(*run, "manifest.json")) if R.root else None
    par = ((m or {}).get("parameters") or {}).get(name)
    return None if not par or par.get("given") else par.get("value")


def creep_k(R):
    rows = read_csv(R.path("creep_k", "k_study.csv")) if R.root else None
    if not rows:
        return None
    k_def = P.REGISTRY["melt_period"].default
    th_def = scene_default(R, "melt_lambda_dt", ("fig4", "particles"))
    path = "creep_k/k_study.csv"
    tab, base_wall, at_def, at_th = [], None, None, None
    for r in rows:
        theta = float(r.get("theta") or 0.0)
        k = num(r, "K", path)
        rate, err = num(r, "rate", path), num(r, "err", path)
        wall = num(r, "wall_s", path)
        if not theta and k == 1:
            base_wall = wall
        if not theta and k == k_def:
            at_def = (num(r, "rel_error", path), err / rate, wall)
        if th_def is not None and theta == th_def:
            at_th = (num(r, "rel_error", path), k, wall)
        label = f"{int(k)}" if not theta else f"adaptive θ = {theta:g} (mean {k:.0f})"
        tab.append([label, f"{rate:.3e} ± {err:.1e}", pct(num(r, "rel_error", path)), f"{wall:.1f}",
                    f"{100 * num(r, 'engine_fraction', path):.0f} %", f"{num(r, 'max_lambda_dt', path):.3f}"])
    md = ["## Melt period K (`make creep-k`)", "",
          "2D creep test at the sweep's largest λ; strain rate relative to K = 1 "
          f"(default K = {k_def}, `melt_period`; adaptive rows: `melt_lambda_dt` = θ, the period set each pass so "
          f"that the melt-weighted λ K Δt is θ"
          + (f"; the Fig. 4 run used θ = {th_def:g}" if th_def is not None else "")
          + ").", "",
          table(["K", "strain rate (1/s)", "error vs K = 1", "wall (s)", "creep engine share", "max λKΔt"], tab), ""]
    head = "–"
    if at_def:
        head = f"K = {k_def}: {pct(at_def[0])} vs K = 1 (noise ±{100 * at_def[1]:.0f} %)"
        if base_wall:
            head += f", {base_wall / at_def[2]:.1f}× cheaper"
    if at_th:
        head += f"; adaptive θ = {th_def:g}: {pct(at_th[0])} (mean K {at_th[1]:.0f})"
        if base_wall:
            head += f", {base_wall / at_th[2]:.1f}× cheaper"
    md.append(f"Runs: `runs/creep_k/` ({R.state('creep_k')}; revision {R.revs('creep_k')}). Wall times are "
              "those of the machine that ran them.")
    return "\n".join(md), [["creep: melt period", head, "–", R.state("creep_k")]]


def calving_cell(R, seeds):
    """The Fig. 2 runs' cell in words (its change to the paper's geometry, eps_c, start) and per seed (seed, class
    letter at the end, criteria of issue 16 met) from analysis/calving_outcome.py; ("", []) without complete runs."""
    cell, classes = "", []
    for p in seeds:
        try:
            run = RunFolder(os.path.dirname(p))
            r = calving_outcome.analyse_run(run)
        except (OSError, ValueError, KeyError) as e:
            print(f"results: {os.path.dirname(p)}: no calving class ({e})", file=sys.stderr)
            continue
        par = run.params
        start = "the paper's start" if par.get("prestress") == "none" and not par.get("fracture_start") else \
            f"prestress {par.get('prestress')}"
        change = change_text(par)
        change = "the paper's geometry" if change == "none (paper)" else change
        cell = (f"{change}, ε_c {eps_text(float(par['eps_c']))}, {start}, {r['damping']}, "
                f"a = {par['a']:g} m")
        met = sum(1 for ok, _ in calving_outcome.paper_criteria(r).values() if ok)
        classes.append((par["seed"], r["late"]["class"][0].upper(), met))
    return cell, classes


POOLED = re.compile(r"All seeds, (early|late): free exponent ([0-9.]+) ± ([0-9.]+)")


def calving(R):
    if not R.root:
        return None
    seeds = sorted(glob.glob(R.path("calving", "seed*", "summary.json")))
    if not seeds:
        return None
    rows, durs, single = [], [], {"early": [], "late": []}
    for p in seeds:
        s = read_json(p)
        name = os.path.basename(os.path.dirname(p))
        dur = s.get("calving_duration_s")
        if dur is not None:
            durs.append(dur)
        for stage in ("early", "late"):
            sp = (s.get("spectra") or {}).get(stage)
            if not sp:
                continue
            sizes = sp.get("sizes") or []
            if not sizes:
                continue
            c = powerlaw_fit.fit_spectrum(sizes, PAPER_TAU_CALVING)
            single[stage].append(c.singles_frac)
            tau = pm(c.free.tau, c.free.tau_err) if c.free else "–"
            rows.append([name, stage, f"{sp.get('t', float('nan')):.0f}", f"{dur:.1f}" if dur is not None else "–",
                         c.pieces, c.largest, f"{tau} ({c.n} pieces)", f"{100 * c.singles_frac:.0f} %"])
    pooled = {}
    fits = R.path("calving", "fits.md")
    if os.path.exists(fits):
        with open(fits) as f:
            for m in POOLED.finditer(f.read()):
                pooled[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    cell, classes = calving_cell(R, seeds)
    md = ["## Calving (Figs. 2, 3A; `make fig2 fig3a`)", "",
          f"The runs of `data/calving.table`, one per seed: {cell}. Fragment sizes early and at the end, with the "
          "free maximum-likelihood fit of the paper's Eq. 2 over the pieces of s ≥ 2, the largest left out "
          "(`analysis/powerlaw_fit.fit_spectrum`).", "",
          table(["run", "stage", "t (s)", "calving duration (s)", "fragments", "largest", "free exponent",
                 "single particles (share of the particles)"], rows), ""]
    head = [cell] if cell else []
    if classes:
        md.append("- Class at the end per seed (A arrest, P partial, C calving, G grinding; report/calving_map.md's "
                  "classes) and issue 16's six criteria met (report/calving_overhang.md lists them): "
                  + ", ".join(f"seed {k} {c} ({n}/6)" for k, c, n in classes) + ".")
        head.append("class at the end per seed " + "".join(c for _, c, _ in classes)
                    + " (" + "/".join(str(n) for _, _, n in classes) + " of 6 criteria)")
    for stage in ("early", "late"):
        if stage in pooled:
            v, e = pooled[stage]
            md.append(f"- Pooled over the seeds, {stage}: free exponent {pm(v, e)} against the paper's "
                      f"{PAPER_TAU_CALVING} ({sigmas(v, e, PAPER_TAU_CALVING):.1f} σ away; `runs/calving/fits.md`).")
            head.append(f"exponent {stage} {pm(v, e)}")
    if durs:
        md.append("- Calving duration (first fracture to 90 % of the bonds broken): "
                  f"{min(durs):.1f}–{max(durs):.1f} s "
                  f"against the paper's {PAPER_CALVING_S[0]}–{PAPER_CALVING_S[1]} s.")
        head.append(f"duration {min(durs):.1f}–{max(durs):.1f} s")
    for stage in ("early", "late"):
        if single[stage]:
            md.append(f"- Single particles, {stage}: {100 * min(single[stage]):.0f}–"
                      f"{100 * max(single[stage]):.0f} % of the particles.")
    md += ["", f"Runs: `runs/calving/` ({R.state('calving')}; revision {R.revs('calving')})."]
    state = R.state("calving")
    if "early" in pooled:
        v, e = pooled["early"]
        state += f"; early exponent {sigmas(v, e, PAPER_TAU_CALVING):.1f} σ from the paper"
    paper = f"exponent {PAPER_TAU_CALVING}; {PAPER_CALVING_S[0]}–{PAPER_CALVING_S[1]} s"
    return "\n".join(md), [["water and calving (Figs. 2, 3A)", "; ".join(head), paper, state]]


def fig4(R):
    path = R.path("fig4", "fig4_compare.csv") if R.root else None
    rows = read_csv(path) if path else None
    if not rows:
        return None
    tab, hs, ws, ae = [], [], [], []
    for r in rows:
        t = num(r, "t_years", "fig4_compare.csv")
        h, w, a = (num(r, k, "fig4_compare.csv") for k in ("height_diff_pct", "width_diff_pct", "area_error"))
        tab.append([f"{t:g}", f"{num(r, 'height_particle_m', 'fig4'):.2f} / {num(r, 'height_fem_m', 'fig4'):.2f}",
                    f"{h:+.1f} %", f"{num(r, 'base_width_particle_m', 'fig4'):.2f} / "
                    f"{num(r, 'base_width_fem_m', 'fig4'):.2f}", f"{w:+.1f} %", f"{100 * a:.1f} %"])
        hs.append(f"{h:+.1f}")
        ws.append(f"{w:+.1f}")
        ae.append(f"{100 * a:.1f}")
    times = "/".join(f"{num(r, 't_years', 'fig4'):g}" for r in rows)
    md = ["## Continuum benchmark (Fig. 4; `make fig4`)", "",
          "`spreading.py` at its defaults against the full-Stokes Glen FEM (`analysis/stokes_spreading.py`) on the "
          "same effective block; area error = area inside exactly one outline / block area.", "",
          table(["t (yr)", "height particle / FEM (m)", "diff", "base width particle / FEM (m)", "diff",
                 "area error"], tab), "",
          f"Runs: `runs/fig4/particles` ({R.state('fig4')}; revision {R.revs('fig4')}); table "
          "`runs/fig4/fig4_compare.csv`."]
    head = f"height {', '.join(hs)} %, base width {', '.join(ws)} % and area error {', '.join(ae)} % at {times} yr"
    return "\n".join(md), [["continuum benchmark (Fig. 4)", head, "– (FEM reference)", R.state("fig4")]]


def slope(R):
    if not R.root:
        return None
    from analysis.slope_plots import critical_bracket
    runs = []
    for p in sorted(glob.glob(R.path("slope", "*", "summary.json"))):
        d = os.path.dirname(p)
        s, m = read_json(p), read_json(os.path.join(d, "manifest.json"))
        if m is None:
            raise BadInput(f"{d}: summary.json without manifest.json")
        par = m.get("parameters", {})
        val = lambda k: (par.get(k) or {}).get("value")  # noqa: E731
        cls = (s.get("classification") or {}).get("class")
        runs.append({"name": os.path.basename(d), "f": val("anchor_fraction"), "seed": val("seed"),
                     "creep": bool(val("creep")), "cls": cls, "status": m.get("status"),
                     "t_switch": (s.get("classification") or {}).get("t_switch"),
                     "v": (s.get("com_velocity") or {}).get("last_tenth_m_per_day"),
                     # the creep engine's report: the manifest's info (summary.json in runs made before 2026-12-24)
                     "fractured": ((m.get("info") or {}).get("creep") or s.get("creep") or {}).get("fractured"),
                     "a": val("a"), "t_end": val("t_end"),
                     "D": round((m.get("info") or {}).get("local_damping", val("local_damping")), 4)})
    if not runs:
        return None
    # the classes as make fig7 derives them from each run's trace (sweep.json), so that every run is judged
    # by today's rule whatever code wrote its summary
    derived = {x["run"]: x for x in (read_json(R.path("slope", "sweep.json")) or {}).get("runs", [])}
    for r in runs:
        if r["name"] in derived and r["status"] == "complete":
            r["cls"], r["t_switch"] = derived[r["name"]]["class"], derived[r["name"]].get("t_switch_s")
    main = [r for r in runs if r["creep"]] or runs
    crit = critical_bracket(main)
    tab = []
    for r in sorted(runs, key=lambda r: (not r["creep"], r["f"], r["seed"])):
        tab.append([r["name"], f"{r['f']:g}", r["seed"], "on" if r["creep"] else "off", r["cls"],
                    f"{r['t_switch']:.1f}" if r["t_switch"] is not None else "–",
                    f"{r['v']:.2f}" if r["v"] is not None else "–",
                    r["fractured"] if r["creep"] and r["fractured"] is not None else "–", r["status"]])
    lo, hi = crit["critical_bracket"]
    surge_v = [r["v"] for r in main if r["cls"] == "surging" and r["f"] == min(x["f"] for x in main)]
    sweep = read_json(R.path("slope", "sweep.json")) or {}
    f3b = sweep.get("fig3b") or {}
    a = sorted({r["a"] for r in main})
    te = sorted({r["t_end"] for r in main})
    dd = sorted({r["D"] for r in main})
    md = ["## Slope and surge (Figs. 5–7, 3B; `make fig5 fig6 fig7 fig3b`)", "",
          f"`slope.py` sweep of the anchored fraction f of the lower base (`data/slope_anchors.table`; a = "
          f"{', '.join(f'{x:g}' for x in a)} m, t_end = {', '.join(f'{x:g}' for x in te)} s, local damping D = "
          f"{', '.join(f'{x:g}' for x in dd)}; class from the largest intact piece's slide ratio). Speed: centre of mass over the last tenth of the run, in "
          "physical m/day (simulated s × A/A_phys).", "",
          table(["run", "f", "seed", "creep", "class", "switch (s)", "speed (m/day)", "bonds fractured", "status"],
                tab), ""]
    classes = sorted({r["cls"] for r in main if r["cls"]})
    md.append(f"- Classes seen (creep on): {', '.join(classes)}.")
    if lo is not None and hi is not None:
        md.append(f"- Critical anchored fraction for quiescence over the run: in ({lo:g}, {hi:g}] "
                  f"(all runs surge from the start up to f = {crit['all_surging_up_to']}).")
    if surge_v:
        md.append(f"- Surge speed of the least-anchored creep-on runs: "
                  f"{', '.join(f'{v:.2f}' for v in surge_v)} m/day (paper: of order {PAPER_SURGE_M_PER_DAY:g}).")
    if f3b.get("tau") is not None:
        md.append(f"- Surge debris (Fig. 3B, runs {', '.join(f3b.get('runs', []))}; {f3b.get('fragments')} "
                  f"fragments without each run's largest, {f3b.get('singles')} of them single particles; fit over "
                  f"s ≥ {f3b.get('s_min', 1)}, {f3b.get('fitted')} fragments): τ = {pm(f3b['tau'], f3b['tau_err'])} against the paper's {PAPER_TAU_SURGE} "
                  f"({sigmas(f3b['tau'], f3b['tau_err'], PAPER_TAU_SURGE):.0f} σ; `runs/slope/sweep.json`).")
    md += ["", f"Runs: `runs/slope/` ({R.state('slope')}; revision {R.revs('slope')})."]
    head = []
    if lo is not None and hi is not None:
        head.append(f"critical anchored fraction in ({lo:g}, {hi:g}]")
    if surge_v:
        head.append(f"surge {sum(surge_v) / len(surge_v):.2f} m/day")
    status = [["slope and surge (Figs. 5–7)", "; ".join(head) + f"; classes: {', '.join(classes)}",
               f"surge ≈ {PAPER_SURGE_M_PER_DAY:g} m/day", R.state("slope")]]
    if f3b.get("tau") is not None:
        status.append(["surge debris (Fig. 3B)", f"τ = {pm(f3b['tau'], f3b['tau_err'])} over s ≥ {f3b.get('s_min', 1)} "
                       f"({f3b.get('fitted')} fragments; {f3b.get('singles')} single particles apart)", f"τ = {PAPER_TAU_SURGE}",
                       f"{sigmas(f3b['tau'], f3b['tau_err'], PAPER_TAU_SURGE):.0f} σ from the paper"])
    return "\n".join(md), status


def stability(report):
    path = os.path.join(report, "stability.csv") if report else None
    rows = read_csv(path) if path else None
    if not rows:
        return None
    verdicts = {}
    for r in rows:
        v = r["verdict"].split(" (")[0]
        verdicts[v] = verdicts.get(v, 0) + 1
    head, md_lines = [], []
    for grp, label in (("dt/limit", "2D"), ("dt/limit 3D", "3D")):
        over = [r for r in rows if r["group"] == grp and "(override)" in r["case"] and r["dt_over_limit"]]
        ok = [float(r["dt_over_limit"]) for r in over if r["verdict"] == "stable"]
        bad = [float(r["dt_over_limit"]) for r in over if r["verdict"] != "stable"]
        if ok:
            s = f"largest stable dt {max(ok):g}× the guard's limit ({label})"
            above = [x for x in bad if x > max(ok)]
            if above:
                s += f", first not stable {min(above):g}×"
            head.append(f"{max(ok):g}× ({label})")
            md_lines.append("- " + s + ".")
    missed = [r for r in rows if r["verdict"].startswith("MISSED")]
    for r in missed:
        md_lines.append(f"- MISSED: {r['group']} {r['case']}: {r['verdict']}.")
    counts = ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items()))
    md = ["## Stability matrix (`make stability`)", "", f"{len(rows)} cases: {counts}.", *md_lines, "",
          f"Table: `{path}` (and `stability.md` beside it); it records no revision."]
    status = [["stability (`make stability`)", "largest stable dt " + ", ".join(head), "–",
               f"{len(rows)} cases, {len(missed)} missed"]]
    return "\n".join(md), status


def error_report(report):
    if not report:
        return None
    files = sorted(glob.glob(os.path.join(report, "report_*.csv")))
    if not files:
        return None
    meta = read_json(os.path.join(report, "report_meta.json")) or {}
    measured = meta.get("measured") or {}
    tab, head = [], []
    for p in files:
        rows = read_csv(p)
        if not rows:
            continue
        name = rows[0].get("verification") or os.path.basename(p)[7:-4]
        base = [r for r in rows if r.get("knob") == "base"]
        done = [r for r in rows if r.get("status") == "complete" and r.get("error") not in ("", None)]
        if not done:
            continue
        best = min(done, key=lambda r: abs(float(r["error"])))
        b = base[0] if base else None
        sig = lambda r: f" ± {100 * float(r['sigma']):.1f}" if r.get("sigma") else ""  # noqa: E731
        bt = f"{pct(float(b['error']))}{sig(b)} ({float(b['wall_s']):.1f} s)" if b and b.get("error") else "–"
        knob = "base" if best.get("knob") == "base" else f"{best.get('knob')} = {best.get('value')}"
        rev = short_rev((measured.get(name) or {}).get("rev") or meta.get("rev"))
        tab.append([name, bt, f"{pct(float(best['error']))}{sig(best)} ({knob}, {float(best['wall_s']):.1f} s)",
                    len(rows), rev])
        if b and b.get("error"):
            head.append(f"{name} {pct(float(b['error']))}")
    md = ["## Error against run time (`make report`)", "",
          "Base-case error of each verification against its outside reference, and the smallest error any measured "
          "setting reached (one knob at a time; `report/report.md` has the plots and the cheapest setting per target).",
          "", table(["verification", "base case", "smallest measured", "rows", "revision"], tab)]
    return "\n".join(md), [["error report (`make report`)", "base: " + ", ".join(head), "–",
                            f"revision {short_rev(meta.get('rev'))}"]]


# ------------------------------------------------------------------ outputs
CALVING_STUDIES = {
    "calving_changes": ("Calving with a changed geometry (`make calving-changes`)",
                        "The calving map's arresting cells with a waterline notch or a bed drop under the front",
                        "calving, changed geometry (`make calving-changes`)"),
    "calving_contacts": ("Calving with contacts softer than the bonds (`make calving-contacts`)",
                         "The 6 m bed-drop cells with contacts made after bonding at a fraction of the bonds' "
                         "stiffness (`contact_stiffness`), beside the same seeds without",
                         "calving, soft contacts and the dashpot (`make calving-contacts`)"),
    "calving_robust": ("Calving against particle size, damping and porosity (`make calving-robust`)",
                       "The 6 m bed-drop cell that still calves at 20 s (D = 0.258, ε_c = 1e-4), at a = 0.5 m with "
                       "the same D, with D from C' at that a and with C' as a full dashpot, and with porosity 0.1; "
                       "and the paper's geometry (no bed drop) at a = 0.5 m and D = 0.258",
                       "calving, bed drop across a, damping and porosity (`make calving-robust`)"),
    "calving_disorder": ("Calving with disordered bond strengths (`make calving-disorder`)",
                         "The calving map's arrest-to-grinding band (the paper's geometry, D = 0.1-0.2) and the 6 m "
                         "bed-drop cell with every bond's strength scaled by a Weibull factor of mean 1 (modulus m), "
                         "beside the same cells with equal strengths",
                         "calving, disordered bond strengths (`make calving-disorder`)"),
    "calving_strength": ("Calving across the paper's failure strain (`make calving-strength`)",
                         "The 6 m bed-drop cells that calve at ε_c = 1e-4 (a = 0.5 m under the C' dashpot and "
                         "D = 0.258 at ε_c = 3e-4, a = 1 m at D from C' at 1.5e-4, 2e-4 and 3e-4), beside the same "
                         "cells at 1e-4, and the paper's geometry in 10 m of water at 2e-4",
                         "calving across ε_c 1.5e-4 to 3e-4 (`make calving-strength`)"),
    "calving_overhang": ("Calving over a longer bed drop (`make calving-overhang`)",
                         "The bed drop lengthened to an overhang of 12-18 m at ε_c = 3e-4, and the 15 m overhang at "
                         "2e-4 and 5e-4, settled first, at a = 0.5 m, and in front of blocks 40-60 m long (the 60 m one also with the "
                         "shear strength 1 and 3 times the tensile and with porosity 0.1; none of these can "
                         "tip over the floor's edge), beside the 6 m bed drop at 3e-4",
                         "calving over a 12-18 m overhang at ε_c 1e-4 to 5e-4 (`make calving-overhang`)"),
    "calving_modulus": ("The full model at the paper's modulus (`make calving-modulus`)",
                        "Issue 16's full model (HiDEM's rule, C' as Eq. 1's dashpot, no local damping) at porosity 0.1 "
                        "with E = 1.35e9 Pa, which leaves the porous assembly the paper's 1e9 Pa, on the 60 m block's "
                        "15 m overhang at ε_c = 1e-4 and 1.5e-4",
                        "calving, the full model at the paper's modulus (`make calving-modulus`)"),
    "calving_validation": ("Checks on calving.py's default cell that its choice never saw (`make calving-validation`)",
                           "The full model's default cell (ε_c = 1.5e-4, chosen on seeds 1-3) on held-out seeds 4-9, at "
                           "ε_c = 1.75e-4, 2e-4 and the paper's 3e-4, settled first, and at a = 0.5 m",
                           "calving, checks on the default cell (`make calving-validation`)"),
}


def eps_text(eps):
    """A failure strain in the tables' own notation: 1e-4, 1.5e-4."""
    m, x = f"{eps:.3e}".split("e")
    return f"{m.rstrip('0').rstrip('.')}e{int(x)}"


def end_letters(rs):
    """The runs' classes at their last snapshot as letters in seed order (A arrest, P partial, C calving, G
    grinding; ? for a run without classes)."""
    return "".join(r["classes"][-1][1][0].upper() if r["classes"] else "?" for r in sorted(rs, key=lambda r: r["seed"]))


def group_runs(runs):
    """A calving study's runs (its json) by cell: {(change, damping, eps_c): [runs]}."""
    cells = {}
    for r in runs:
        cells.setdefault((r["change"], r["damping"], r["eps_c"]), []).append(r)
    return cells


def overhang_cells(report, keep, pages=("calving_overhang",)):
    """The cells of the pages' json (report/calving_overhang.json unless told) whose (change, damping) ``keep``
    accepts, by eps_c, settled and porosity: [(key, runs, pooled fits by stage)]; None without the first page."""
    docs = [read_json(os.path.join(report, p + ".json")) if report else None for p in pages]
    if not docs[0] or not docs[0].get("runs"):
        return None
    docs = [d for d in docs if d and d.get("runs")]
    pooled = {(c["change"], c["damping"], c["eps_c"]): c["pooled"] for d in docs for c in d.get("cells", [])}
    cells = group_runs(r for d in docs for r in d["runs"] if keep(r["change"], r["damping"]))
    return [(key, rs, pooled.get(key) or {}) for key, rs in
            sorted(cells.items(), key=lambda kv: (kv[0][2], "settled" in kv[0][0], "porosity" in kv[0][0], kv[0][0]))]


def pooled_text(fits):
    """'τ ± err (pieces) / τ ± err (pieces)' of a cell's pooled fits early and late; '– (pieces)' under a fit."""
    def one(stage):
        f = fits.get(stage)
        if not f:
            return "–"
        return f"– ({f['n']})" if f["tau"] is None else f"{f['tau']:.2f} ± {f['tau_err']:.2f} ({f['n']})"
    return one("early") + " / " + one("late")


def meet_all(rs):
    """How many of the runs meet every one of issue 16's criteria."""
    return sum(1 for r in rs if r.get("criteria") and all(r["criteria"].values()))


MODEL_PAGES = ("calving_overhang", "calving_modulus")   # the pages graded against issue 16's six criteria; the README tabulates their full-model cells


def full_model_rows(report):
    """Issue 16's model in full (HiDEM's rule, the dashpot C', no local damping) in the MODEL_PAGES' json:
    per cell its seeds, classes at the end, seeds meeting all six criteria, bonds broken where every seed arrests,
    and the pooled Eq. 2 exponent early and late; None without that page."""
    cells = overhang_cells(report, lambda change, damping: HIDEM_RULE in change
                           and damping.startswith(FULL_MODEL_DAMPING), MODEL_PAGES)
    if cells is None:
        return None
    rows = []
    for (change, _, eps), rs, fits in cells:
        label = ", ".join([eps_text(eps)] + [x for x in change.split(", ")
                                             if x.startswith(("settled", "porosity", "a =", "E "))])
        letters = end_letters(rs)
        if set(letters) == {"A"} and all("bonds_broken" in r for r in rs):
            letters += " (" + ", ".join(str(r["bonds_broken"]) for r in sorted(rs, key=lambda r: r["seed"])) + " bonds)"
        rows.append([label, str(len(rs)), letters, str(meet_all(rs)), pooled_text(fits)])
    return rows


def eps_rows(report):
    """The 60 m overhang cell at a = 1 m under D from C' and the scene's shear criterion across eps_c: seeds that
    crack, seeds meeting all six criteria, pooled Eq. 2 exponent early and late; None without that page."""
    cells = overhang_cells(report, lambda change, damping: change == EPS_CELL and damping == EPS_DAMPING)
    if cells is None:
        return None
    def cracked(rs):     # '–' for a page written before the runs' bonds broken were kept
        if not all("bonds_broken" in r for r in rs):
            return "–"
        return f"{sum(1 for r in rs if r['bonds_broken'] > 0)}/{len(rs)}"
    return [[eps_text(eps), cracked(rs), f"{meet_all(rs)}/{len(rs)}", pooled_text(fits)]
            for (_, _, eps), rs, fits in cells]


def readme_tables(report):
    """The README's generated tables: {(begin, end): block} for those whose page exists."""
    out = {}
    specs = [(MODEL_BEGIN, MODEL_END, full_model_rows, MODEL_PAGES,
              ["cell (ε_c)", "seeds", "classes at the end", "meet all six",
               "pooled τ 5 s after fracture is live / at the end (pieces)"]),
             (EPS_BEGIN, EPS_END, eps_rows, ("calving_overhang",), ["ε_c", "seeds that crack", "meet all six criteria",
                                                                  "pooled τ early / late (s ≥ 2; pieces)"])]
    for begin, end, rows_of, sources, header in specs:
        rows = rows_of(report)
        pages = [p for p in sources if report and os.path.exists(os.path.join(report, p + ".json"))]
        if rows:
            out[(begin, end)] = "\n".join([begin, "", table(header, rows), "", "Generated by `make results` from "
                                           + " and ".join(f"[report/{p}.md](report/{p}.md)" for p in pages) + ".",
                                           "", end])
    return out


def calving_changes(report, name="calving_changes"):
    """The section and status row of a calving study's page (``name``.json: calving_changes.py's runs)."""
    doc = read_json(os.path.join(report, name + ".json")) if report else None
    if not doc or not doc.get("runs"):
        return None
    title, intro, row = CALVING_STUDIES[name]
    cells = group_runs(doc["runs"])
    lines, best, per_change, per_cell = [], None, {}, {}
    for (change, damping, eps), rs in sorted(cells.items(), key=lambda kv: str(kv[0])):
        n = sum(1 for r in rs if r["calving_at_any"])
        late = sum(1 for r in rs if r["classes"] and r["classes"][-1][1] == "calving")
        grind = sum(1 for r in rs if r["classes"] and r["classes"][-1][1] == "grinding")
        e = eps_text(eps)
        lines.append(f"- {change}, {damping}, ε_c = {e}: {n} of {len(rs)} seeds calve at some snapshot, "
                     f"{late} still at the end, {grind} grind.")
        if change != "none (paper)" and n and (best is None or (late, n) > best[0]):
            best = ((late, n), f"{change} ({damping}, ε_c {e}): {n}/{len(rs)} seeds calve, {late} at the end")
        per_cell[(change, damping)] = (late, grind, len(rs))
        t = per_change.setdefault((change, damping.startswith("dashpot")), [0, 0, 0])
        t[0], t[1], t[2] = t[0] + late, t[1] + grind, t[2] + len(rs)
    if name == "calving_contacts":       # each stiffness over both dampings: calving and grinding at the end
        def label(key):
            change, dashpot = key
            return ((change.split(", ")[-1] if "contacts ×" in change else "contacts × 1")
                    + (" with the dashpot C′" if dashpot else ""))
        head = [f"{label(c)}: {v[0]}/{v[2]} calve at the end, {v[1]}/{v[2]} grind"
                for c, v in sorted(per_change.items(), key=lambda kv: (not kv[0][1], label(kv[0])), reverse=True)]
    elif name == "calving_robust":       # every cell: what changed against the a = 1 m, porosity 0.01 cell
        def label(change, damping):
            extra = ", ".join(x for x in change.split(", ") if x.startswith(("a =", "porosity"))) or "a = 1 m"
            return f"{extra}{'' if 'bed drop' in change else ', no bed drop'}, {damping}"
        head = [f"{k}: {v[0]}/{v[2]} calve at the end, {v[1]}/{v[2]} grind"
                for k, v in sorted((label(*c), v) for c, v in per_cell.items())]
    elif name in ("calving_disorder", "calving_strength"):
        # per group (strengths, geometry, a, eps_c): each damping's seeds as their class at the end, in letters
        def label(change, eps):
            parts = change.split(", ")
            m = [x.replace("strengths Weibull ", "Weibull ") for x in parts if x.startswith("strengths Weibull")]
            size = [x for x in parts if x.startswith("a =")] or ["a = 1 m"]
            e = eps_text(eps)
            water = [x for x in parts if x.startswith("water")]
            return ", ".join((m or ["equal strengths"]) + (["bed drop"] if "bed drop" in change else ["paper geometry"])
                             + water + (size if name == "calving_strength" else []) + [f"ε_c {e}"])
        groups = {}
        for (change, damping, eps), rs in cells.items():
            groups.setdefault(label(change, eps), []).append((damping, end_letters(rs)))
        head = [f"{k}: " + ", ".join(f"{d} {e}" for d, e in sorted(v)) for k, v in sorted(groups.items())]
        head[0] = "class at the end per seed (A arrest, P partial, C calving, G grinding): " + head[0]
    elif name in MODEL_PAGES:
        # per cell (overhang, start, a, eps_c): its seeds' class at the end, and how many of issue 16's six criteria
        # each seed meets
        def label(change, eps):
            parts = change.split(", ")
            drop = [x.split(",")[0].replace("bed drop", "overhang") for x in parts if x.startswith("bed drop")]
            rest = [x for x in parts if x.startswith(("block", "a =", "settled", "shear strength", "porosity",
                                                      "contacts", "E "))]
            return ", ".join((drop or ["no overhang"]) + rest + [f"ε_c {eps_text(eps)}"])
        head = []
        for (change, damping, eps), rs in sorted(cells.items(), key=lambda kv: (kv[0][2], kv[0][0])):
            met = "/".join(str(sum(r.get("criteria", {}).values())) for r in sorted(rs, key=lambda r: r["seed"]))
            head.append(f"{label(change, eps)}: {end_letters(rs)} ({met} of 6 criteria)")
        head[0] = ("class at the end per seed (A arrest, P partial, C calving, G grinding) and issue 16's criteria "
                   "met per seed: " + head[0])
    else:
        head = [best[1]] if best else []
    md = [f"## {title}", "",
          f"{intro}; classes of `analysis/calving_outcome.py` (issue 16's criteria) at every snapshot.", "", *lines, "",
          f"Table: `report/{name}.md`."]
    total = sum(1 for r in doc["runs"] if r["calving_at_any"])
    n = f"{total} of {len(doc['runs'])} runs calve at some snapshot"
    if name in MODEL_PAGES:
        full = meet_all(doc["runs"])
        n += f", {full} meet every criterion"
    status = [[row, "; ".join(head) or "no run calves", "calves at the paper's parameters", n]]
    return "\n".join(md), status


def surge_study(report):
    doc = read_json(os.path.join(report, "surge_study.json")) if report else None
    if not doc or not doc.get("probability"):
        return None
    b = doc["probability"]["new"]["bracket"]
    pooled = b.get("pooled_from")
    g = lambda x: "–" if x is None else f"{x:g}"  # noqa: E731   (None: no such f in the runs)
    head = [f"quiescence bracket ({g(b['last_with_a_surge'])}, {g(b['no_surge_from'])}] by the largest piece "
            f"(slides at r ≥ {doc['ratio']:g} or breaks up)"]
    if pooled:
        head[0] += (f": {pooled['surge']}/{pooled['n']} leave quiescence from f = {g(b['no_surge_from'])}, "
                    f"P < {pooled['ci'][1]:.2f}")
    lo = doc["probability"]["new"].get("logistic") or {}
    if lo.get("f50") is not None:
        head.append(f"f50 = {lo['f50']:.2f} ({lo['ci'][0]:.2f}, {lo['ci'][1]:.2f})")
    fit = doc.get("fig3b", {}).get("fits", {}).get("2", {}).get("power_law")
    if fit:
        head.append(f"Fig. 3B τ = {pm(fit['tau'], fit['tau_err'])} over s ≥ 2")
    old = doc["probability"]["old"].get("bracket", {})
    md = ["## Surge study (`make surge-study`)", "",
          f"{len(doc['runs'])} creep runs of the slope sweep and its extra seeds; phase from the largest intact "
          "piece's downslope speed against free sliding.", "", *["- " + h + "." for h in head]]
    if old:
        md.append(f"- By the old mobile-mass classes the bracket is ({g(old.get('last_with_a_surge'))}, "
                  f"{g(old.get('no_surge_from'))}] (–: every run counts as surging or switched).")
    md += ["", "Table: `report/surge_study.md`."]
    return "\n".join(md), [["slope: surge probability (`make surge-study`)", "; ".join(head), "τ = 2.3",
                             f"{len(doc['runs'])} runs, {doc['conf']:.0%} intervals"]]


def weertman(report):
    doc = read_json(os.path.join(report, "weertman_slab.json")) if report else None
    if not doc or not doc.get("runs"):
        return None
    head, lines = [], []
    slowest = {}    # (scheme, energy, a) -> the smallest simulated A run: the status row's entry
    for r in doc["runs"]:
        if "steady_error" in r:
            k = (r["relax_volume"], r["relax_flip"], r.get("melt_energy", "full"), r["a"])
            if k not in slowest or r["A"] < slowest[k]["A"]:
                slowest[k] = r
    for r in doc["runs"]:
        if "steady_error" not in r:
            continue
        scheme = f"{r['relax_volume']} volume rule, flips {r['relax_flip']:g}"
        energy = r.get("melt_energy", "full")
        q = r.get("creep_time_ratio")
        lines.append(f"- {r['name']} ({scheme}, melt energy {energy}, A = {r['A']:.2g}, creep/elastic time "
                     f"{q:.2g}, a = {r['a']:g} m): {pct(r['steady_error'])} against "
                     f"e = A (ρ g H / 4)³" + (f"; FEM {pct(r['fem_rate'] / r['fem_e'] - 1)}" if "fem_rate" in r
                                                 else "") + ".")
        if r is slowest[(r["relax_volume"], r["relax_flip"], energy, r["a"])]:
            short = r["relax_volume"] + ("+flips" if r["relax_flip"] > 0 else "")
            head.append(f"{short}, {energy}, a {r['a']:g} m: {pct(r['steady_error'])}")
    fem = [r["fem_rate"] / r["fem_e"] - 1 for r in doc["runs"] if "fem_rate" in r]
    if fem:
        head.append(f"FEM {pct(fem[0])}")
    md = ["## Spreading against Weertman's exact rate (`make weertman`)", "",
          "A slab ten times wider than thick on a frictionless bed; true strain rate of its central half over "
          "the last two thirds of each run. The status row gives, for each scheme, melt energy and particle "
          "size, the run at the slowest simulated ice (the largest creep time over the slab's elastic response "
          "time; below about 15 the rate is inertia-limited).", "", *lines, "",
          "Table: `report/weertman_slab.md`."]
    return "\n".join(md), [["creep: wide slab vs Weertman (`make weertman`)", "; ".join(head),
                             "– (exact solution)", f"{len(doc['runs'])} runs; each entry at its slowest simulated A"]]


def spreading_shapes(report):
    doc = read_json(os.path.join(report, "spreading_shapes.json")) if report else None
    if not doc or not doc.get("verdicts"):
        return None
    head, lines = [], []
    main = [v for v in doc["verdicts"] if v["settings"] == doc["main_settings"]]
    for v in main:
        head.append(f"{v['shape']} (a {v['a_m']:g} m, to {v['t_max_years']:g} yr): height ≤ {v['height_max_pct']:.1f} %, "
                    f"base width ≤ {v['width_max_pct']:.1f} %, thinning {pct(v['thinning_last_pct'] / 100)}")
    for r in doc["runs"]:
        last = r["rows"][-1]
        lines.append(f"- {r['run']} ({r['W_m']:g} x {r['H_m']:g} m, {r['settings']} settings, "
                     f"a = {r['a_m']:g} m, A = {r['A']:.3g}, "
                     f"creep/elastic time {r['creep_time_ratio_median']:.3g}, {r['status']}): at {last['t_years']:g} yr "
                     f"height {pct(last['height_pct'] / 100)}, base width {pct(last['width_pct'] / 100)}, thinning "
                     f"{pct(last['thinning_pct'] / 100)}, widening {pct(last['widening_pct'] / 100)} against the FEM.")
    ok = sum(v["within_goal"] for v in main)
    md = ["## Spreading of three block shapes against the FEM (`make spreading-shapes`)", "",
          f"The study's settings: {doc['main_settings']} (the status row), the others variants; the "
          "simulated E and A from one rule each. Height and base width relative to the FEM's; thinning and widening "
          "compare the changes since t = 0.", "", *lines, "",
          "Table: `report/spreading_shapes.md`."]
    return "\n".join(md), [["creep: block shapes vs FEM (`make spreading-shapes`)", "; ".join(head),
                             "– (FEM reference)", f"{ok} of {len(main)} shapes within "
                                                  f"{doc['goal_pct']:g} % at the finer a"]]


def results(runs, report):
    R = Runs(runs)
    parts = [f(R) for f in (verification, glen, creep_k, calving, fig4, slope)]
    parts += [stability(report), error_report(report), calving_changes(report), calving_changes(report, "calving_contacts"),
              calving_changes(report, "calving_robust"), calving_changes(report, "calving_disorder"),
              calving_changes(report, "calving_strength"), calving_changes(report, "calving_overhang"),
              calving_changes(report, "calving_modulus"), calving_changes(report, "calving_validation"),
              weertman(report), spreading_shapes(report),
              surge_study(report)]
    names = ["verification (make verification)", "Glen's law (make glen)", "melt period (make creep-k)",
             "calving (make fig2 fig3a)", "Fig. 4 (make fig4)", "slope (make fig5 fig6 fig7 fig3b)",
             "stability (make stability)", "error report (make report)", "calving changes (make calving-changes)",
             "calving contacts (make calving-contacts)", "calving robustness (make calving-robust)",
             "calving disorder (make calving-disorder)", "calving across eps_c (make calving-strength)",
             "calving overhang (make calving-overhang)", "calving at the paper's modulus (make calving-modulus)",
             "calving validation (make calving-validation)", "Weertman slab (make weertman)",
             "block shapes (make spreading-shapes)", "surge study (make surge-study)"]
    assert len(names) == len(parts), "one name per part of the page"
    revs = {}
    for m in R.man.values():
        r = short_rev(m.get("git_revision"))
        revs[r] = revs.get(r, 0) + 1
    src = ", ".join(f"{r} ({n} runs)" for r, n in sorted(revs.items())) or "none"
    return R, parts, names, src


def results_page(runs, report, parts, names, src, R, timing=None):
    hours = R.wall() / 3600
    md = ["# Measured results", "",
          "Generated by `make results` (`analysis/results_page.py`) from the outputs of `make figures`; do not edit by "
          "hand. Every number below is read from a run folder or a table a make target wrote.", "",
          f"- Runs folder: `{runs}` ({len(R.man)} run folders; their manifests' git revision: {src}; "
          "`+dirty` = uncommitted changes in that checkout). Sum of the runs' wall times: "
          f"{hours:.2f} h (several ran at a time)." + (f" {timing}" if timing else ""),
          f"- Reports folder: `{report}`.", ""]
    missing = [n for n, p in zip(names, parts) if p is None]
    if missing:
        md += ["Not run (no outputs found): " + "; ".join(missing) + ".", ""]
    md += ["## Summary", "", status_table(parts), ""]
    for p in parts:
        if p:
            md += [p[0], ""]
    return "\n".join(md).rstrip() + "\n"


def status_table(parts):
    rows = [r for p in parts if p for r in p[1]]
    return table(["stage", "headline", "paper", "state"], rows)


def status_block(parts, src, timing=None):
    return "\n".join([BEGIN, "", status_table(parts), "",
                      f"Generated by `make results` from the runs of `make figures` (git revision {src}); "
                      "the full page with every number: [report/results.md](report/results.md)."
                      + (f" {timing}" if timing else ""), "", END])


def write(path, text):
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def replace_block(text, begin, end, block):
    """``text`` with everything from ``begin`` to ``end`` (both included) replaced by ``block``; None without them.
    A ``begin`` indented on its line (inside a list item) indents every line of ``block`` the same."""
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        return None
    indent = text[text.rfind("\n", 0, i) + 1:i]
    if indent.strip():
        indent = ""
    block = "\n".join(indent + x if (x and k) else x for k, x in enumerate(block.split("\n")))
    return text[:i] + block + text[j + len(end):]


def update_readme(path, block, tables=None):
    """Replace the README's status block, and each of ``tables`` ({(begin, end): block}) where it has its markers."""
    if not os.path.exists(path):
        raise BadInput(f"{path}: no such README")
    with open(path) as f:
        text = f.read()
    new = replace_block(text, BEGIN, END, block)
    if new is None:
        raise BadInput(f"{path}: no '{BEGIN}' ... '{END}' block to replace")
    for (begin, end), table_block in (tables or {}).items():
        new = replace_block(new, begin, end, table_block) or new
    write(path, new)


# ------------------------------------------------------------------ parameter page
GROUPS = [("RUN", "Run control"), ("BLOCK", "Block geometry"), ("ICE", "Ice: bonds, fracture, damping"),
          ("ENV", "Environment: gravity, tilt, floor"),
          ("CREEP", "Creep: melting and refreezing (with `creep` and the `relax_*` options)"),
          ("WATER", "Water: buoyancy and drag (with `water`)"), ("SLOPE", "Slope bed and overburden")]


def fmt_default(d):
    return f"{d:g}" if isinstance(d, float) else repr(d) if isinstance(d, str) else str(d)


def scene_tables():
    """Each scene's ``TABLE = params.select(...)``, read without importing the scene (a scene imports
    YADE): the groups and extra names it selects, and the defaults it changes."""
    out = {}
    for path in sorted(glob.glob(os.path.join(ROOT, "yade_scripts", "*.py"))):
        with open(path) as f:
            tree = ast.parse(f.read(), path)
        for node in tree.body:
            if (isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "TABLE" for t in node.targets)
                    and isinstance(node.value, ast.Call) and node.value.args):
                try:
                    terms = terms_of(node.value.args[0], path)
                    changed = {k.arg: ast.literal_eval(k.value) for k in node.value.keywords}
                except ValueError:
                    raise BadInput(f"{path}: TABLE = params.select(...) is not made of params groups, "
                                   "name lists and literal defaults") from None
                out[os.path.basename(path)] = (terms, changed)
    return out


def terms_of(node, path):
    """['RUN', 'BLOCK', ..., 'creep', ...]: the groups (upper case) and names summed in a select()."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        return terms_of(node.left, path) + terms_of(node.right, path)
    if isinstance(node, ast.Attribute) and getattr(node.value, "id", None) == "params":
        return [node.attr]
    if isinstance(node, ast.List):
        return [ast.literal_eval(e) for e in node.elts]
    raise ValueError(path)


def parameters_page():
    reg = P.REGISTRY
    md = ["# Parameters", "",
          "Generated from `engines/run/params.py` (`params.describe`) by "
          "`/usr/bin/python3 analysis/results_page.py params=docs/parameters.md runs=- out=- readme=-` (also run by "
          "`make results`); `tests/test_fuzz.py` checks that every row equals the registry. Do not edit by hand.", "",
          "Every parameter has one definition with its unit, default, range and source. A scene selects groups of "
          "them and a few names (`params.select`), and may change a default (last section); the manifest records "
          "the value used. Bad input stops a run before anything is written, with one line naming the parameter "
          "and exit status 2.", ""]
    seen = set()
    for g, title in GROUPS:
        names = list(getattr(P, g))
        if g == "CREEP":
            names = ["creep"] + names + [n for n in reg if n.startswith("relax_")]
        if g == "WATER":
            names = ["water"] + names
        names = [n for n in names if n in reg and n not in seen]
        seen.update(names)
        md += [f"## {title} (`params.{g}`)", "", P.describe({n: reg[n] for n in names}), ""]
    rest = [n for n in reg if n not in seen]
    md += ["## Scene-specific (verification and paper scenes)", "", P.describe({n: reg[n] for n in rest}), ""]
    md += ["## Scenes: what each selects and the defaults it changes", "",
           "| scene | selects | defaults changed from the registry |", "|---|---|---|"]
    for scene, (terms, changed) in scene_tables().items():
        sel = " + ".join(t if t.isupper() else f"`{t}`" for t in terms)
        ch = ", ".join(f"`{k}={fmt_default(v)}`" for k, v in changed.items())
        md.append(f"| `yade_scripts/{scene}` | {sel} | {ch or '–'} |")
    return "\n".join(md) + "\n"


# ------------------------------------------------------------------ main
def main(argv=None):
    try:
        v, _ = P.parse(TABLE, argv)
    except P.ParamError as e:
        P.fail(e)
    skip = lambda k: v[k] == "-"  # noqa: E731
    try:
        runs = None if skip("runs") else v["runs"]
        report = None if skip("report") else v["report"]
        if runs is not None and not os.path.isdir(runs):
            raise BadInput(f"runs={runs}: no such folder (make figures writes runs/)")
        if not (skip("out") and skip("readme")):
            R, parts, names, src = results(runs, report)
            if not any(parts):
                raise BadInput(f"nothing to report: no outputs of make figures under runs={runs}")
            timing = R.figures_timing()
            if not skip("out"):
                write(v["out"], results_page(runs, report, parts, names, src, R, timing))
            if not skip("readme"):
                update_readme(v["readme"], status_block(parts, src, timing), readme_tables(report))
        if not skip("params"):
            write(v["params"], parameters_page())
    except BadInput as e:
        P.fail(e)
    except (KeyError, TypeError, ValueError, AttributeError) as e:   # a file of an unexpected shape
        P.fail(f"malformed input under runs={v['runs']} / report={v['report']}: {type(e).__name__}: {e}")


if __name__ == "__main__":
    main()
