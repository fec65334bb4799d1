#!/usr/bin/python3
"""The paper's Fig. 2 (calving snapshots) and Fig. 3A (fragment-size spectra).

    calving_figures.py fig2=figures/fig2_calving.png [times=0,1,2,5,10,40] RUN
    calving_figures.py fig3a=figures/fig3a_fragments.png table=runs/calving/fits.md RUN [RUN ...]

RUN are complete output folders of ``yade_scripts/calving.py`` (one per seed).
Fig. 2 shows the first run's snapshots (those nearest ``times``, else all),
particles coloured by fragment (connected component of the intact-bond graph;
single particles grey), with the water line and the sea floor.  Fig. 3A shows,
for every run, the log-binned n(s) of every piece early in the event (the snapshot
nearest the run's ``early_time``) and at the end, and the Eq. 2 lines n(s) ~ s^-tau
exp(-s/s0) (theory exponent tau = (2D-1)/D, and the free fit) fitted to all runs' late
pieces by the fit convention of analysis/powerlaw_fit.fit_spectrum: maximum likelihood
over s >= 2, each run's largest piece left out, single particles and the largest piece
reported apart, and the likelihood-ratio test of the theory exponent.  The table
(printed, and written to ``table``) lists each run's calving duration and those fits.
Bad arguments: one line naming the parameter, exit 2.
Imports no YADE.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import fragments, powerlaw_fit  # noqa: E402
from analysis.run_folder import RunFolder, RunFolderError, as_argument, read_snapshot, split_argv  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "fig2": params.Param("fig2", str, "", "-", "Fig. 2 image of the first RUN's snapshots (empty: not drawn)",
                         "choice"),
    "times": params.Param("times", list, [], "s", "Fig. 2: simulated times, each shown by the nearest snapshot "
                          "(empty: every snapshot)", "choice (make fig2: 0,1,2,5,10,40)", lo=0, hi=1e9),
    "fig3a": params.Param("fig3a", str, "", "-", "Fig. 3A image of the fragment spectra of every RUN "
                          "(empty: not drawn)", "choice"),
    "table": params.Param("table", str, "", "-", "Fig. 3A: markdown file of the fits (empty: printed only)",
                          "choice"),
}


S_MIN = 2     # smallest size fitted (the fit convention of analysis/powerlaw_fit.fit_spectrum)
CALVING_PARAMS = ("dim", "seed", "Lx", "Lz", "water_level", "early_time")    # what the figures read


def _snapshots(run):
    """[(t, particles_csv, bonds_csv)] of every snapshot of a RunFolder."""
    return [(run.snapshot_time(k), *run.snapshot_files(k)) for k in range(len(run))]


def eq2_pmf(s, tau, s0, s_min=1, s_max=10 ** 6):
    """Normalised discrete Eq. 2, p(s) = s^-tau exp(-s/s0) / Z over s_min..s_max."""
    grid = np.arange(s_min, s_max + 1, dtype=float)
    z = np.sum(grid ** -tau * np.exp(-grid / s0))
    s = np.asarray(s, dtype=float)
    return s ** -tau * np.exp(-s / s0) / z


def plot_fig2(run, path, times=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    run = RunFolder(run) if not isinstance(run, RunFolder) else run
    par = run.params
    snaps = _snapshots(run)
    if times:
        snaps = [min(snaps, key=lambda s: abs(s[0] - t)) for t in times]
    n = len(snaps)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    rng = np.random.default_rng(0)
    palette = plt.get_cmap("tab20")(np.arange(20))
    xs = []
    loaded = []
    for t, pcsv, bcsv in snaps:
        snap = read_snapshot(pcsv, bcsv)
        loaded.append((t, snap))
        xs.append(snap.pos[:, 0])
    xlo, xhi = min(x.min() for x in xs) - 3, max(x.max() for x in xs) + 3
    # a floor that drops bed_drop_depth lower bed_drop_x behind the front face (engines/yade/bed_drop.py)
    drop_x, drop_depth = float(par.get("bed_drop_x") or 0.0), float(par.get("bed_drop_depth") or 0.0)
    step = xs[0].max() + loaded[0][1].radius[0] - drop_x if drop_x > 0 else None
    for ax, (t, snap) in zip(axes.ravel(), loaded):
        x, z, r0 = snap.pos[:, 0], snap.pos[:, 2], snap.radius[0]
        fr = fragments.fragments_of(snap)
        order = np.argsort(-fr.counts)
        colour_of = np.empty((len(fr.counts), 4))
        for rank, lab in enumerate(order):
            colour_of[lab] = palette[rank % 20] if fr.counts[lab] > 1 else (0.6, 0.6, 0.6, 1.0)
        rng.shuffle(palette[1:])
        c = colour_of[fr.labels]
        # marker size in points^2 so discs of diameter 2r roughly touch
        ax.scatter(x, z, s=8, c=c, linewidths=0)
        ax.axhline(par["water_level"], color="tab:blue", lw=1.2)
        bottom = -2.0 if step is None else -r0 - drop_depth - 2.0
        ax.axhspan(bottom - 5, par["water_level"], color="tab:blue", alpha=0.08, lw=0)
        if step is None:
            zf = z.min() - r0
            ax.axhline(0.0 - r0 if zf > -1 else zf, color="saddlebrown", lw=2)
        else:
            ax.plot([xlo, step, step, xhi], [-r0, -r0, -r0 - drop_depth, -r0 - drop_depth], color="saddlebrown",
                    lw=2)
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(bottom, max(par["Lz"] + 3, z.max() + 2))
        ax.set_aspect("equal")
        big = int(fr.counts.max())
        ax.set_title(f"t = {t:.0f} s: {fr.n_fragments} fragments, largest {big}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    bed = "" if step is None else (f", the floor {drop_depth:g} m deeper under its front {drop_x:g} m")
    fig.suptitle(f"Calving of a {par['Lx']:.0f} m x {par['Lz']:.0f} m block in {par['water_level']:.0f} m of water"
                 f"{bed}, eps_c {par.get('eps_c', float('nan')):g}, a = {par.get('a', float('nan')):g} m (seed "
                 f"{par['seed']}); colours: fragments, grey: single particles", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def spectra(run, early_time):
    """{"early": (t, sizes), "late": (t, sizes)}: fragment sizes (particles) of the snapshot
    nearest ``early_time`` and of the last one."""
    run = RunFolder(run) if not isinstance(run, RunFolder) else run
    out = {}
    for label, k in (("early", run.nearest_snapshot(early_time)), ("late", -1)):
        out[label] = (run.snapshot_time(k), fragments.fragments_of(run.snapshot(k)).counts)
    return out


def pooled_fit(spectra_list, tau0, s_min=2):
    """Eq. 2 fitted (free and with tau = tau0) to the pieces of s >= s_min of several runs, each
    run's largest piece left out, with the likelihood-ratio test of tau = tau0: (free, fixed, p, n)."""
    sample = np.concatenate([powerlaw_fit.fit_sample(c, s_min=s_min) for c in spectra_list])
    t = powerlaw_fit.exponent_test(sample, tau0, s_min)
    return t["free"], t["fixed"], t["lr"]["p_value"], int(sample.size)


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
        run = RunFolder(run) if not isinstance(run, RunFolder) else run
        par, summ = run.params, run.summary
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
            rows.append(dict(fit=powerlaw_fit.fit_spectrum(sizes, tau, s_min=S_MIN), seed=par["seed"], stage=label,
                             t=t, duration=summ.get("calving_duration_s")))
            pooled[label].append(np.asarray(sizes))
    tau = powerlaw_fit.theory_exponent(dim)
    pooled_fits = {}
    for stage in ("late", "early"):
        try:
            pooled_fits[stage] = pooled_fit(pooled[stage], tau, S_MIN)
        except (ValueError, RuntimeError, FloatingPointError) as e:
            pooled_fits[stage] = str(e)
    line_stage = next((st for st in ("late", "early") if not isinstance(pooled_fits[st], str)), None)
    if line_stage is not None:
        ff, fp, _, n_fit = pooled_fits[line_stage]
        # the fitted pieces' share of all pieces scales the line onto n(s) of every piece
        share = n_fit / sum(len(c) for c in pooled[line_stage])
        s = np.logspace(np.log10(S_MIN), np.log10(max(int(c.max()) for c in pooled[line_stage])), 100)
        ax.loglog(s, share * eq2_pmf(s, tau, fp.s0, s_min=S_MIN), "k-",
                  label=f"Eq. 2, exponent {tau:.2f}, s0 = {fp.s0:.0f} ({line_stage}, all seeds)")
        ax.loglog(s, share * eq2_pmf(s, ff.tau, ff.s0, s_min=S_MIN), "k--",
                  label=f"free fit, exponent {ff.tau:.2f} ± {ff.tau_err:.2f} ({line_stage}, all seeds)")
    if ys:      # the axis shows the data; a steep fit line leaves it below the lowest point
        ax.set_ylim(min(ys) / 30.0, max(ys) * 3.0)
    ax.set_xlabel("fragment size s (particles)")
    ax.set_ylabel("n(s) (probability per unit size)")
    ax.legend(fontsize=7)
    ax.set_title("Fragment sizes of the calving block (Fig. 3A)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    lines = [f"Fit convention: Eq. 2 by maximum likelihood over the pieces of s >= {S_MIN} particles, the largest "
             "piece left out; single particles and the largest piece reported apart (shares of the particles); "
             f"LR p: likelihood-ratio test of the exponent {tau:.2f} against the free fit (chi^2, 1 dof).", "",
             "| seed | stage | t (s) | calving duration (s) | fragments | largest | largest share | singles share | "
             f"fitted (decades) | free exponent | s0 (free) | s0 (exponent {tau:.2f}) | LR p |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f = r["fit"]
        if f.free is None:
            fit_cells = f"fit failed ({f.error}) | – | – | –"
        else:
            fit_cells = (f"{f.free.tau:.2f} ± {f.free.tau_err:.2f} | {f.free.s0:.3g} | "
                         f"{f.fixed.s0:.3g} ± {f.fixed.s0_err:.2g} | {f.lr_p:.2g}")
        dur = f"{r['duration']:.1f}" if r["duration"] is not None else "-"
        lines.append(f"| {r['seed']} | {r['stage']} | {r['t']:.0f} | {dur} | {f.pieces} | {f.largest} | "
                     f"{100 * f.largest_frac:.0f} % | {100 * f.singles_frac:.0f} % | {f.n} ({f.decades:.1f}) | "
                     f"{fit_cells} |")
    lines.append("")
    for stage in ("early", "late"):
        pf = pooled_fits[stage]
        if isinstance(pf, str):
            lines.append(f"All seeds, {stage}: no fit ({pf}).")
        else:
            fr, fx, p, n_fit = pf
            lines.append(f"All seeds, {stage}: free exponent {fr.tau:.2f} ± {fr.tau_err:.2f}, s0 = {fr.s0:.3g}; "
                         f"theory {tau:.2f} (LR p = {p:.2g}); fixed-exponent s0 = {fx.s0:.3g} ± {fx.s0_err:.2g} "
                         f"({n_fit} fragments of s >= {S_MIN}, each run's largest left out).")
    text = "\n".join(lines) + "\n"
    if table_path:
        os.makedirs(os.path.dirname(table_path) or ".", exist_ok=True)
        with open(table_path, "w") as f:
            f.write(text)
    return text


def check_runs(paths):
    """RunFolders of the paths; raises ParamError ('RUN') unless each is a complete calving run
    with a summary and snapshots."""
    if not paths:
        raise params.ParamError("RUN", "give at least one calving run folder")
    runs = []
    for path in paths:
        run = RunFolder(path)
        with as_argument("RUN"):
            if not run.has_summary():
                raise RunFolderError(f"{path} has no summary.json (run not complete)")
            run.require_complete()
            run.summary
            if len(run) == 0:
                raise RunFolderError(f"run {path} has no snapshots")
            missing = [k for k in CALVING_PARAMS if k not in run.params]
            if missing:
                raise RunFolderError(f"run {path} is not a calving run (no parameter {missing[0]})")
        runs.append(run)
    return runs


def main(argv):
    paths, words = split_argv(argv)
    try:
        kw, _ = params.parse(PARAMS, words)
        runs = check_runs(paths)
    except params.ParamError as e:
        params.fail(e)
    if kw["fig2"]:
        plot_fig2(runs[0], kw["fig2"], kw["times"])
    if kw["fig3a"]:
        print(plot_fig3a(runs, kw["fig3a"], kw["table"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
