#!/usr/bin/python3
"""Fragment spectra of 3D calving runs against Eq. 2 (D = 3), beside the 2D runs (issue 19).

    calving_3d.py RUN [RUN ...] [times=2,5] [out=report/calving_3d.md] [fig=figures/calving_3d.png]

RUN are complete output folders of ``yade_scripts/calving.py``, 3D (``dim=3``) and 2D runs mixed;
each run's dimension D comes from its manifest and sets the theory exponent tau = (2D-1)/D
(analysis/powerlaw_fit.theory_exponent: 5/3 in 3D, 1.5 in 2D).

Per run:

* outcome (analysis/calving_outcome.analyse_run): class at the early snapshot and at the last one,
  bonds broken, first crack, the class at every snapshot;
* cost (manifest): particles, initial bonds, dt, steps, simulated time, wall time, wall time per
  simulated second, steps/s and particle-steps/s;
* per time of ``times`` (the snapshot nearest each, so a run's actual snapshot time is reported):
  fragments (analysis/fragments.py: connected components of the intact-bond graph), the singles
  (count and mass fraction) and the largest piece (particles and mass fraction) apart, and Eq. 2
  fitted by maximum likelihood (analysis/powerlaw_fit.fit_eq2) to the fragments of s >= 2 particles
  without the largest piece (by mass): free (tau, s0) and with tau fixed at the theory value; the
  likelihood-ratio test of the fixed tau against the free fit (powerlaw_fit.exponent_test, chi^2 with 1 dof).

The same fits are made to the seeds of one group (dimension, particle diameter a, local damping
from the manifest's info) pooled per time; groups are listed in the order of their first run on
the command line, a snapshot that is the nearest to two times once.  ``fig``: log-binned n(s) (probability per unit size
over s >= 2, largest piece left out) of every run, one panel per time, one colour per group, with
the pooled Eq. 2 lines (theory exponent, and free) of each group of more than one run.  ``out``:
a markdown page of the numbers; without it the page is printed.  Bad arguments: one line naming
the parameter, exit 2.  Imports no YADE.
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import calving_outcome, fragments, powerlaw_fit  # noqa: E402
from analysis.run_folder import as_argument, split_argv  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "times": params.Param("times", list, [2.0, 5.0], "s", "times of the spectra (nearest snapshot of each run)",
                          "choice", lo=0, hi=1e9),
    "out": params.Param("out", str, "", "-", "markdown page (empty: printed only)", "choice"),
    "fig": params.Param("fig", str, "", "-", "figure file (empty: none)", "choice"),
}
S_MIN = 2          # fits over fragments of at least this many particles


# ------------------------------------------------------------------ maths
def cost(manifest):
    """Cost numbers of one run from its manifest: particles, bonds (initial), dt (s), steps,
    t_sim (s), wall_s, wall_per_sim_s (wall s per simulated s), steps_per_s, particle_steps_per_s,
    restarted.  A manifest with ``segments`` has the wall time of all its segments; an older one
    resumed with ``restart=1`` has its last segment's only, and its rates are nan."""
    info = manifest.get("info", {})
    n, steps = int(info["particles"]), int(manifest["steps"])
    wall, t_sim = float(manifest["wall_s"]), float(manifest["t_sim"])
    restarted = bool(manifest.get("parameters", {}).get("restart", {}).get("value", False))
    ok = wall > 0 and (not restarted or "segments" in manifest)
    return {"particles": n, "bonds": int(info["bonds_initial"]), "dt": manifest.get("dt"), "steps": steps,
            "t_sim": t_sim, "wall_s": wall, "restarted": restarted, "wall_partial": not ok,
            "wall_per_sim_s": wall / t_sim if ok and t_sim > 0 else math.nan,
            "steps_per_s": steps / wall if ok else math.nan,
            "particle_steps_per_s": n * steps / wall if ok else math.nan}


def spectrum(counts, masses, tau0):
    """Numbers of one spectrum: calving_outcome.spectrum_numbers plus singles (count), the fitted
    sample's size n_fit and powerlaw_fit.exponent_test (key ``test``: None where it cannot be fitted)."""
    nums = calving_outcome.spectrum_numbers(counts, masses)
    nums["class"] = calving_outcome.classify(nums)
    nums["singles"] = int(np.sum(np.asarray(counts) == 1))
    sample = powerlaw_fit.fit_sample(counts, masses, S_MIN)
    nums["n_fit"] = int(sample.size)
    nums["sample"] = sample
    try:
        nums["test"] = powerlaw_fit.exponent_test(sample, tau0, S_MIN)
    except powerlaw_fit.FIT_ERRORS:
        nums["test"] = None
    return nums


# ------------------------------------------------------------------ runs
def analyse_run(run, times):
    p = run.params
    dim = int(p["dim"])
    tau0 = powerlaw_fit.theory_exponent(dim)
    damping = run.info.get("local_damping", p.get("local_damping"))
    out = {"run": run, "name": run.path, "dim": dim, "seed": p["seed"], "a": p["a"], "tau0": tau0,
           "damping": damping, "group": (dim, float(p["a"]), round(float(damping), 3)),
           "outcome": calving_outcome.analyse_run(run), "cost": cost(run.manifest), "spectra": []}
    for t in times:
        k = run.nearest_snapshot(t)
        fr = fragments.fragments_of(run.snapshot(k))
        out["spectra"].append({"t_asked": t, "t": run.snapshot_time(k),
                               **spectrum(fr.counts, fr.masses, tau0)})
    return out


def group_text(g):
    return f"{g[0]}D, a = {g[1]:g} m, D = {g[2]:g}"


def pooled(results, group, j):
    """powerlaw_fit.exponent_test of the fitted samples of all runs of one group (dimension, a, local
    damping) at time index j (or None)."""
    rs = [r for r in results if r["group"] == group]
    if not rs:
        return None
    sample = np.concatenate([r["spectra"][j]["sample"] for r in rs])
    base = {"runs": len(rs), "n": int(sample.size), "sample": sample,
            "t": sorted({round(r["spectra"][j]["t"], 2) for r in rs})}
    try:
        return {**base, **powerlaw_fit.exponent_test(sample, powerlaw_fit.theory_exponent(group[0]), S_MIN)}
    except powerlaw_fit.FIT_ERRORS:
        return {**base, "free": None}


# ------------------------------------------------------------------ figure
def eq2_pmf(s, tau, s0, s_min=S_MIN, s_max=10 ** 6):
    """Discrete Eq. 2 normalised over s_min..s_max (s0 = inf: power law)."""
    grid = np.arange(s_min, s_max + 1, dtype=float)
    beta = 0.0 if not math.isfinite(s0) else 1.0 / s0
    z = np.sum(grid ** -tau * np.exp(-beta * grid))
    s = np.asarray(s, dtype=float)
    return s ** -tau * np.exp(-beta * s) / z


def plot(results, pools, times, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(times), figsize=(5.2 * len(times), 4.4), squeeze=False)
    groups = list(dict.fromkeys(r["group"] for r in results))
    palette = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    colour = {g: palette[k % len(palette)] for k, g in enumerate(groups)}
    markers = "osD^v<>"
    for j, ax in enumerate(axes[0]):
        ys = []
        for g in groups:
            dim = g[0]
            rs = [r for r in results if r["group"] == g]
            for k, r in enumerate(rs):
                sp = r["spectra"][j]
                if sp["n_fit"] == 0:
                    continue
                b = fragments.log_binned_distribution(sp["sample"], bins_per_decade=4, s_min=S_MIN)
                m = b.n > 0
                ys.extend(b.n[m].tolist())
                ax.loglog(b.centres[m], b.n[m], markers[k % len(markers)], color=colour[g], ms=5,
                          mfc="none" if dim == 2 else None,
                          label=f"{group_text(g)}, seed {r['seed']} (t = {sp['t']:.3g} s)")
            pl = pools.get((g, j))
            if pl and pl.get("free") is not None and pl["runs"] > 1:
                s = np.logspace(np.log10(S_MIN), np.log10(max(int(pl["sample"].max()), 3)), 100)
                fx, ff = pl["fixed"], pl["free"]
                ax.loglog(s, eq2_pmf(s, fx.tau, fx.s0), "-", color=colour[g], lw=1,
                          label=f"{dim}D Eq. 2, τ = {fx.tau:.2f}, s0 = {fx.s0:.3g} (seeds pooled)")
                ax.loglog(s, eq2_pmf(s, ff.tau, ff.s0), "--", color=colour[g], lw=1,
                          label=f"{dim}D free, τ = {ff.tau:.2f} ± {ff.tau_err:.2f}, s0 = {ff.s0:.3g} (pooled)")
        if ys:
            ax.set_ylim(min(ys) / 10.0, max(ys) * 3.0)
        ax.set_xlabel("fragment size s (particles)")
        ax.set_ylabel("n(s), s ≥ 2, largest left out")
        ax.set_title(f"t ≈ {times[j]:g} s", fontsize=10)
        ax.legend(fontsize=6)
    fig.suptitle("Fragment sizes of the calving slab, 3D vs 2D (Eq. 2)", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


# ------------------------------------------------------------------ page
def _g(x, fmt=".3g"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _s0(f):
    return "∞" if not math.isfinite(f.s0) else f"{f.s0:.3g} ± {_g(f.s0_err, '.2g')}"


def _test_cells(test):
    if test is None:
        return "– | – | – | –"
    fr, fx, lr = test["free"], test["fixed"], test["lr"]
    return (f"{fr.tau:.2f} ± {_g(fr.tau_err, '.2f')} | {_s0(fr)} | {_s0(fx)} | "
            f"{lr['statistic']:.3g}, p = {lr['p_value']:.2g}")


def render(results, pools, times, others):
    lines = ["# 3D calving slab: fragment spectrum against Eq. 2 (issue 19)", "",
             "Generated by `make calving-3d` (`analysis/calving_3d.py`) from the runs of `data/calving3d.table` "
             "(3D) and, beside them, `data/calving2d.table` (2D, calving.py's former defaults, pinned in the table), both `yade_scripts/calving.py`; the particle "
             "diameter a and the local damping of each run are in the cost table (data/calving3d.table says why "
             "the 3D runs differ from the 2D defaults there). Fits: Eq. 2, n(s) ~ s^-τ exp(-s/s0), maximum likelihood over the fragments "
             f"of s ≥ {S_MIN} particles without the largest piece (by mass); singles and the largest piece are "
             "given apart. τ theory (2D-1)/D: 5/3 in 3D, 3/2 in 2D. LR: likelihood-ratio statistic of τ fixed at "
             "the theory value against τ free (χ², 1 dof; small p rejects the theory exponent). s0 in particles; "
             "∞: the likelihood's maximum is the pure power law. Spectra at the snapshot nearest each time.", "",
             "## Cost", "",
             "| run | dim | a (m) | local damping | particles | bonds | dt (s) | steps | t_sim (s) | wall (s) "
             "| wall per simulated s (s) | steps/s | particle-steps/s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        c = r["cost"]
        lines.append(f"| {r['name']} | {r['dim']} | {r['a']:g} | {r['damping']:.3g} | {c['particles']} | {c['bonds']} | {_g(c['dt'])} | "
                     f"{c['steps']} | {c['t_sim']:.3g} | {c['wall_s']:.0f}{' (last segment, restart=1)' if c['restarted'] and c['wall_partial'] else ''} | "
                     f"{_g(c['wall_per_sim_s'])} | {_g(c['steps_per_s'])} | {_g(c['particle_steps_per_s'])} |")
    lines += ["", "## Outcome", "",
              "| run | dim | seed | class early | class late (t) | bonds broken | first crack (s) | duration (s) "
              "| sequence |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        o = r["outcome"]
        lines.append(f"| {r['name']} | {r['dim']} | {r['seed']} | {o['early']['class']} ({o['early']['t']:.3g} s) | "
                     f"{o['late']['class']} ({o['late']['t']:.3g} s) | {o['bonds_broken']}/{o['bonds_initial']} | "
                     f"{_g(o['first_crack_s'])} | {_g(o['duration_s'])} | {calving_outcome.seq_text(o['sequence'])} |")
    lines += ["", "## Spectra", "",
              "| run | dim | t (s) | class | fragments | singles (mass) | largest (mass) | bergs (mass) | n fitted "
              "| τ free | s0 free | s0 (τ theory) | LR τ = theory |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for j in range(len(times)):
        for r in results:
            sp = r["spectra"][j]
            if any(r["spectra"][i]["t"] == sp["t"] for i in range(j)):   # snapshot already listed
                continue
            lines.append(f"| {r['name']} | {r['dim']} | {sp['t']:.3g} | {sp['class']} | {sp['fragments']} | "
                         f"{sp['singles']} ({sp['singles_fraction']:.1%}) | {sp['largest']} "
                         f"({sp['largest_fraction']:.1%}) | {sp['bergs']} ({sp['berg_fraction']:.1%}) | "
                         f"{sp['n_fit']} | {_test_cells(sp['test'])} |")
    lines += ["", "## Seeds pooled", "",
              "| runs of | t (s) | runs | n fitted | τ theory | τ free | s0 free | s0 (τ theory) "
              "| LR τ = theory |", "|---|---|---|---|---|---|---|---|---|"]
    seen = set()
    for (g, j), pl in pools.items():
        if pl is None or (g, tuple(pl["t"])) in seen:      # a time whose snapshots are already listed
            continue
        seen.add((g, tuple(pl["t"])))
        cells = _test_cells(pl if pl.get("free") is not None else None)
        lines.append(f"| {group_text(g)} | {', '.join(f'{x:g}' for x in pl['t'])} | {pl['runs']} | {pl['n']} | "
                     f"{powerlaw_fit.theory_exponent(g[0]):.3g} | {cells} |")
    if others:
        lines += ["", "Not analysed (not complete): " + ", ".join(f"{n} ({s})" for n, s in others) + "."]
    return "\n".join(lines) + "\n"


def check_runs(paths):
    """calving_outcome.check_runs (complete runs, and the others apart), and at least one complete run."""
    runs, others = calving_outcome.check_runs(paths)
    if not runs:
        raise params.ParamError("RUN", "give at least one complete calving run folder")
    return runs, others


def main(argv):
    paths, words = split_argv(argv)
    try:
        kw, _ = params.parse(PARAMS, words)
        if not kw["times"]:
            raise params.ParamError("times", "give at least one time")
        runs, others = check_runs(paths)
        with as_argument("RUN"):
            results = [analyse_run(r, kw["times"]) for r in runs]
    except params.ParamError as e:
        params.fail(e)
    order = list(dict.fromkeys(r["group"] for r in results))     # groups in command-line order
    results.sort(key=lambda r: (order.index(r["group"]), r["seed"], r["name"]))
    pools = {(g, j): pooled(results, g, j) for g in order for j in range(len(kw["times"]))}
    if kw["fig"]:
        plot(results, pools, kw["times"], kw["fig"])
    page = render(results, pools, kw["times"], others)
    if kw["out"]:
        os.makedirs(os.path.dirname(kw["out"]) or ".", exist_ok=True)
        with open(kw["out"], "w") as f:
            f.write(page)
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
