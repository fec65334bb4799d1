#!/usr/bin/python3
"""The paper's Fig. 2 (calving snapshots) and Fig. 3A (fragment-size spectra).

    calving_figures.py fig2=figures/fig2_calving.png fig3a=figures/fig3a_fragments.png \
        table=runs/calving/fits.md RUN [RUN ...]

RUN are output folders of ``yade_scripts/calving.py`` (one per seed).  Fig. 2
shows the first run's snapshots, particles coloured by fragment (connected
component of the intact-bond graph; single particles grey), with the water line
and the sea floor.  Fig. 3A shows, for every run, the log-binned n(s) early in the
event and at the end, and the Eq. 2 line n(s) ~ s^-tau exp(-s/s0) with the
theory exponent tau = (2D-1)/D and s0 fitted to all runs' late fragments
(maximum likelihood, analysis/powerlaw_fit.py).  The table lists each run's
calving duration and the fits (exponent fixed and free, with standard errors).
Imports no YADE.
"""
import json
import os
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import fragments, powerlaw_fit  # noqa: E402


def _snapshots(run):
    idx = pd.read_csv(os.path.join(run, "snapshots", "snapshots.csv"))
    return [(float(r["t"]), os.path.join(run, "snapshots", r["particles"]), os.path.join(run, "snapshots", r["bonds"]))
            for _, r in idx.iterrows()]


def run_parameters(run):
    """The run's parameter values from its manifest ({name: {value, unit, given}})."""
    man = json.load(open(os.path.join(run, "manifest.json")))
    return man, {k: (v["value"] if isinstance(v, dict) and "value" in v else v) for k, v in man["parameters"].items()}


def eq2_pmf(s, tau, s0, s_min=1, s_max=10 ** 6):
    """Normalised discrete Eq. 2, p(s) = s^-tau exp(-s/s0) / Z over s_min..s_max."""
    grid = np.arange(s_min, s_max + 1, dtype=float)
    z = np.sum(grid ** -tau * np.exp(-grid / s0))
    s = np.asarray(s, dtype=float)
    return s ** -tau * np.exp(-s / s0) / z


def fit_row(sizes, tau_theory):
    out = {"fragments": int(len(sizes)), "largest": int(max(sizes))}
    for name, kw in (("fixed", {"tau": tau_theory}), ("free", {})):
        try:
            f = powerlaw_fit.fit_eq2(sizes, **kw)
            out[name] = f
        except (ValueError, RuntimeError, FloatingPointError) as e:
            out[name] = str(e)
    return out


def plot_fig2(run, path, times=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    man, par = run_parameters(run)
    snaps = _snapshots(run)
    if times is not None:
        snaps = [min(snaps, key=lambda s: abs(s[0] - t)) for t in times]
    n = len(snaps)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    rng = np.random.default_rng(0)
    palette = plt.get_cmap("tab20")(np.arange(20))
    xs = []
    for t, pcsv, bcsv in snaps:
        xs.append(pd.read_csv(pcsv)["x"].to_numpy())
    xlo, xhi = min(x.min() for x in xs) - 3, max(x.max() for x in xs) + 3
    for ax, (t, pcsv, bcsv) in zip(axes.ravel(), snaps):
        p = pd.read_csv(pcsv)
        fr = fragments.fragments_from_snapshot(pcsv, bcsv)
        order = np.argsort(-fr.counts)
        colour_of = np.empty((len(fr.counts), 4))
        for rank, lab in enumerate(order):
            colour_of[lab] = palette[rank % 20] if fr.counts[lab] > 1 else (0.6, 0.6, 0.6, 1.0)
        rng.shuffle(palette[1:])
        c = colour_of[fr.labels]
        # marker size in points^2 so discs of diameter 2r roughly touch
        ax.scatter(p["x"], p["z"], s=8, c=c, linewidths=0)
        ax.axhline(par["water_level"], color="tab:blue", lw=1.2)
        ax.axhspan(-5, par["water_level"], color="tab:blue", alpha=0.08, lw=0)
        zf = p["z"].min() - p["radius"].iloc[0]
        ax.axhline(0.0 - p["radius"].iloc[0] if zf > -1 else zf, color="saddlebrown", lw=2)
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(-2, max(par["Lz"] + 3, p["z"].max() + 2))
        ax.set_aspect("equal")
        big = int(fr.counts.max())
        ax.set_title(f"t = {t:.0f} s: {fr.n_fragments} fragments, largest {big}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.suptitle(f"Calving of a {par['Lx']:.0f} m x {par['Lz']:.0f} m block in {par['water_level']:.0f} m of water "
                 f"(seed {par['seed']}); colours: fragments, grey: single particles", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def spectra(run, early_time):
    snaps = _snapshots(run)
    early = min(snaps, key=lambda s: abs(s[0] - early_time))
    late = snaps[-1]
    out = {}
    for label, (t, pcsv, bcsv) in (("early", early), ("late", late)):
        out[label] = (t, fragments.fragments_from_snapshot(pcsv, bcsv).counts)
    return out


def plot_fig3a(runs, path, table_path=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows, pooled = [], {"early": [], "late": []}
    fig, ax = plt.subplots(figsize=(6, 4.6))
    markers = "osD^v"
    dim = None
    ys = []
    for k, run in enumerate(runs):
        man, par = run_parameters(run)
        summ = json.load(open(os.path.join(run, "summary.json")))
        dim = par["dim"]
        tau = powerlaw_fit.theory_exponent(dim)
        sp = spectra(run, par["early_time"])
        for label, (t, sizes) in sp.items():
            b = fragments.log_binned_distribution(sizes, bins_per_decade=4)
            m = b.n > 0
            ys.extend(b.n[m].tolist())
            ax.loglog(b.centres[m], b.n[m], markers[k % 5], mfc="none" if label == "early" else None,
                      color="tab:orange" if label == "early" else "tab:blue", ms=5,
                      label=f"seed {par['seed']} {label} (t = {t:.0f} s)")
            r = fit_row(sizes, tau)
            r.update(run=run, seed=par["seed"], stage=label, t=t,
                     duration=summ.get("calving_duration_s"), wall=man.get("wall_s"))
            rows.append(r)
            pooled[label].extend(int(s) for s in sizes)
    tau = powerlaw_fit.theory_exponent(dim)
    pooled_fits = {}
    for stage in ("late", "early"):
        try:
            pooled_fits[stage] = (powerlaw_fit.fit_eq2(pooled[stage], tau=tau), powerlaw_fit.fit_eq2(pooled[stage]))
        except (ValueError, RuntimeError, FloatingPointError) as e:
            pooled_fits[stage] = str(e)
    line_stage = next((st for st in ("late", "early") if not isinstance(pooled_fits[st], str)), None)
    if line_stage is not None:
        fp, ff = pooled_fits[line_stage]
        s = np.logspace(0, np.log10(max(pooled[line_stage])), 100)
        ax.loglog(s, eq2_pmf(s, tau, fp.s0), "k-",
                  label=f"Eq. 2, exponent {tau:.2f}, s0 = {fp.s0:.0f} ({line_stage}, all seeds)")
        ax.loglog(s, eq2_pmf(s, ff.tau, ff.s0), "k--",
                  label=f"free fit, exponent {ff.tau:.2f} ± {ff.tau_err:.2f} ({line_stage}, all seeds)")
    if ys:      # the axis shows the data; a steep fit line leaves it below the lowest point
        ax.set_ylim(min(ys) / 30.0, max(ys) * 3.0)
    ax.set_xlabel("fragment size s (particles)")
    ax.set_ylabel("n(s) (probability per unit size)")
    ax.legend(fontsize=7)
    ax.set_title("Fragment sizes of the calving block (Fig. 3A)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    lines = ["| seed | stage | t (s) | calving duration (s) | fragments | largest | s0 (exponent fixed "
             f"{tau:.2f}) | free exponent | s0 (free) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fx, fr = r["fixed"], r["free"]
        fxs = f"{fx.s0:.3g} ± {fx.s0_err:.2g}" if not isinstance(fx, str) else "fit failed"
        frt = f"{fr.tau:.2f} ± {fr.tau_err:.2f}" if not isinstance(fr, str) else "fit failed"
        frs = f"{fr.s0:.3g} ± {fr.s0_err:.2g}" if not isinstance(fr, str) else "-"
        dur = f"{r['duration']:.1f}" if r["duration"] is not None else "-"
        lines.append(f"| {r['seed']} | {r['stage']} | {r['t']:.0f} | {dur} | {r['fragments']} | {r['largest']} | "
                     f"{fxs} | {frt} | {frs} |")
    lines.append("")
    for stage in ("early", "late"):
        pf = pooled_fits[stage]
        if isinstance(pf, str):
            lines.append(f"All seeds, {stage}: no fit ({pf}; {len(pooled[stage])} fragments, largest "
                         f"{max(pooled[stage])}).")
        else:
            fx, fr = pf
            lines.append(f"All seeds, {stage}: free exponent {fr.tau:.2f} ± {fr.tau_err:.2f}, s0 = {fr.s0:.3g}; "
                         f"theory {tau:.2f}; fixed-exponent s0 = {fx.s0:.3g} ± {fx.s0_err:.2g} "
                         f"({len(pooled[stage])} fragments).")
    text = "\n".join(lines) + "\n"
    if table_path:
        os.makedirs(os.path.dirname(table_path) or ".", exist_ok=True)
        with open(table_path, "w") as f:
            f.write(text)
    return text


def main(argv):
    kw = dict(a.split("=", 1) for a in argv if "=" in a)
    runs = [a for a in argv if "=" not in a]
    if not runs:
        sys.exit("calving_figures.py: give at least one calving run folder")
    for r in runs:
        if not os.path.exists(os.path.join(r, "summary.json")):
            sys.exit(f"calving_figures.py: {r} has no summary.json (run not complete)")
    if "fig2" in kw:
        times = [float(x) for x in kw["times"].split(",")] if "times" in kw else None
        plot_fig2(runs[0], kw["fig2"], times)
    if "fig3a" in kw:
        print(plot_fig3a(runs, kw["fig3a"], kw.get("table")))


if __name__ == "__main__":
    main(sys.argv[1:])
