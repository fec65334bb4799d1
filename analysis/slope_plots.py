"""Figures of the slope sweep (paper Figs. 5, 6, 7 and 3B) from saved runs (no YADE).

    /usr/bin/python3 analysis/slope_plots.py SWEEP_DIR [figdir=figures] [only=fig5,fig6,fig7,fig3b]
                     [out=SWEEP_DIR/sweep.json]

SWEEP_DIR holds one folder per run (data/slope_anchors.table).  Writes

* fig5_surge.png      -- snapshots of the surging run with the smallest anchored
  fraction (seed 1 where there is a choice): particles green where all their
  initial bonds are intact (elastic), grey where one broke (viscous), anchors red,
  drawn in the world frame (the slope descends to the right at the tilt angle);
* fig6_quiescent.png  -- the same for the quiescent run with the largest anchored
  fraction below 1 (else the fully anchored one);
* fig7_kinetic_energy.png -- Ekin(t) of every run, coloured by anchored fraction,
  markers for runs that stay surging or quiescent or disintegrate, lines for runs
  that switched, with the switch marked; beside it the class's measure, the slide ratio of the
  largest intact piece (analysis/slope_classify.py), with its threshold;
* fig3b_surge_fragments.png -- fragment-size distribution n(s) of the final state
  of the surging runs (pooled; the largest fragment of each run left out), with the
  maximum-likelihood power law over s >= 2 (single particles counted apart) and its
  +-1 sigma band, and the paper's s^-2.3;
* sweep.json -- per run: anchored fraction, seed, class, switch time, COM
  velocities; the critical anchored fraction bracket; the fitted exponent.

The figures and the bracket use the sweep proper: its creep runs, unless it holds more
creep-off runs; the rest (``critical_comparison``) are comparison lines in Fig. 7.
Only ``only``'s figures are drawn; sweep.json is written every time, whole (the Fig. 5 and 6 runs and
the Fig. 3B fit whichever figures are drawn), so parallel calls agree.  Bad arguments:
one line naming the parameter, exit 2, before anything is written.
"""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import fragments, powerlaw_fit, slope_classify  # noqa: E402
from analysis.run_folder import split_argv, subruns  # noqa: E402
from engines.model import paper  # noqa: E402
from engines.run import params  # noqa: E402

FIGURES = ("fig5", "fig6", "fig7", "fig3b")
PARAMS = {
    "figdir": params.Param("figdir", str, "figures", "-", "folder of the figures", "Makefile FIG"),
    "only": params.Param("only", str, ",".join(FIGURES), "-", "comma-separated figures to draw, of "
                         + ", ".join(FIGURES), "make fig5 ... fig3b"),
    "out": params.Param("out", str, "", "-", "sweep table (empty: SWEEP_DIR/sweep.json)", "choice"),
}


def load_runs(sweep):
    """The sweep's runs: complete ones (summary, class re-derived from the largest piece's slide ratio in
    the timeseries) and failed ones with a timeseries (class "failed"); each a dict name, dir, run
    (RunFolder), p (parameters), m (manifest), f (anchored fraction), seed, creep, status, s (summary or
    None), cls.  A run recorded before the timeseries had the largest piece (``v_largest``) is refused
    (ParamError on SWEEP_DIR): its class would come from another measure."""
    runs = []
    for rf in subruns(sweep):
        m, p = rf.manifest, rf.params
        r = {"name": os.path.basename(rf.path), "dir": rf.path, "run": rf, "p": p, "m": m,
             "f": p["anchor_fraction"], "seed": p["seed"], "creep": bool(p.get("creep")), "status": m.get("status")}
        if m.get("status") == "complete":
            r["s"] = rf.summary
            # re-classified from the trace, so a change of the threshold needs no rerun
            ts = rf.timeseries
            if "v_largest" not in ts:
                raise params.ParamError("SWEEP_DIR", f"{rf.path} has no v_largest record (run before the slide "
                                        "ratio was recorded): rerun it")
            r["s"]["classification"].update(slope_classify.classify_slide(
                ts["t"], ts["v_largest"], p["g"] * np.sin(p["tilt"]), n_largest=ts["n_largest"],
                n=r["s"]["particles"]))
            r["cls"] = r["s"]["classification"]["class"]
        elif m.get("status") == "failed" and rf.has_timeseries():
            r["s"], r["cls"] = None, "failed"          # stopped by the stability guard: Ekin trace only
        else:
            continue
        runs.append(r)
    return runs


def critical_bracket(runs):
    """Largest fraction whose runs all surge (from the start) and smallest from which every
    run (and every larger fraction) stays quiescent; switched runs lie in between.  The
    critical anchored fraction (no surge, not even a late one) lies in critical_bracket =
    (largest fraction with a surging or switched run, all_quiescent_from]."""
    fr = sorted({r["f"] for r in runs})
    cls = {f: {r["cls"] for r in runs if r["f"] == f} for f in fr}
    quiet_from = None
    for f in reversed(fr):
        if cls[f] == {"quiescent"}:
            quiet_from = f
        else:
            break
    surge = [f for f in fr if cls[f] == {"surging"} and (quiet_from is None or f < quiet_from)]
    moving = [f for f in fr if cls[f] - {"quiescent"}]
    return {"all_surging_up_to": max(surge) if surge else None, "all_quiescent_from": quiet_from,
            "last_with_a_surge_or_switch": max(moving) if moving else None,
            "critical_bracket": [max(moving) if moving else None, quiet_from],
            "classes": {str(f): sorted(cls[f]) for f in fr}}


def world(x, z, tilt):
    """Slope frame (x downslope along the bed, z normal to it) to the world frame."""
    c, s = np.cos(tilt), np.sin(tilt)
    return x * c + z * s, -x * s + z * c


def plot_snapshots(run, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection
    rf = run["run"]
    tilt = run["p"]["tilt"]
    scale = run["p"]["A"] / run["p"]["A_phys"]
    s0 = rf.snapshot(0)
    x0 = s0.pos[:, 0].min() - 0.5 * run["p"]["a"]
    zb = s0.pos[:, 2].min() - 0.5 * run["p"]["a"]
    anchors = run["m"]["info"].get("anchors_m", [])
    fig, axes = plt.subplots(len(rf), 1, figsize=(10, 2.1 * len(rf)), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    for ax, k in zip(axes, range(len(rf))):
        snap = rf.snapshot(k)
        # elastic: every bond of the first snapshot still intact (bonds matched by particle id)
        el = slope_classify.elastic_mask(snap.n_particles, snap.index_of(s0.bond_ids), snap.bonds)
        X, Z = world(snap.pos[:, 0] - x0, snap.pos[:, 2] - zb, tilt)
        col = np.where(el, "tab:green", "0.55")
        ax.add_collection(EllipseCollection(2 * snap.radius, 2 * snap.radius, 0, units="xy",
                                            offsets=np.column_stack([X, Z]), offset_transform=ax.transData,
                                            facecolors=col, edgecolors="none"))
        bx = np.array([-30.0, 900.0])
        BX, BZ = world(bx, 0 * bx, tilt)
        ax.plot(BX, BZ, color="k", lw=0.8)
        for a, c in anchors:
            AX, AZ = world(np.array([a, c]), np.zeros(2), tilt)
            ax.plot(AX, AZ, color="red", lw=3)
        t = rf.snapshot_time(k)
        ax.text(0.99, 0.9, f"t = {t:.1f} s sim = {t * scale / 86400:.1f} d", transform=ax.transAxes, ha="right",
                va="top", fontsize=9)
        ax.set_aspect("equal")
    last = rf.snapshot(-1)
    Xe, Ze = world(last.pos[:, 0] - x0, last.pos[:, 2] - zb, tilt)
    axes[0].set_xlim(min(-20.0, Xe.min() - 10), max(Xe.max(), 200.0) + 10)
    axes[0].set_ylim(min(Ze.min(), world(np.array([Xe.max()]), np.zeros(1), tilt)[1][0]) - 10,
                     max(Ze.max(), 60.0) + 10)
    axes[-1].set_xlabel("m (world frame)")
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_ke(runs, path):
    """Fig. 7: Ekin(t) of every run (left, as the paper) and the slide ratio of its largest piece, the
    class's measure (right, with the threshold)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fr = sorted({r["f"] for r in runs})
    cmap = plt.get_cmap("viridis")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    for r in runs:
        ts = r["run"].timeseries
        c = cmap(fr.index(r["f"]) / max(1, len(fr) - 1))
        lab = f"f={r['f']:g} s{r['seed']}{'' if r['creep'] else ' no creep'} ({r['cls']})"
        tr, rr = (slope_classify.slide_ratio(ts["t"], ts["v_largest"], r["p"]["g"] * np.sin(r["p"]["tilt"]))
                  if "v_largest" in ts else (None, None))
        if r["cls"] == "failed":
            ax.plot(ts["t"], ts["Ekin"], "--", color="0.3", lw=1, label=lab + ": stopped unstable")
            continue
        if r["cls"] == "switched":
            ax.plot(ts["t"], ts["Ekin"], "-", color=c, lw=1.5, label=lab)
            bx.plot(tr, rr, "-", color=c, lw=1.5)
            tsw = r["s"]["classification"]["t_switch"]
            k = int(np.argmin(np.abs(ts["t"] - tsw)))
            ax.plot([tsw], [ts["Ekin"].iloc[k]], "kx", ms=9, mew=2)
        else:
            mk = {"surging": "o", "quiescent": "s"}.get(r["cls"], "^")
            every = max(1, len(ts) // 40)
            ax.plot(ts["t"], ts["Ekin"], mk, color=c, ms=3, markevery=every, label=lab, ls="none",
                    mfc="none" if r["creep"] else c)
            bx.plot(tr, rr, mk, color=c, ms=3, markevery=every, ls="none", mfc="none" if r["creep"] else c)
    bx.axhline(slope_classify.SLIDE_RATIO, color="0.4", ls=":", lw=1, label="threshold")
    ax.set_yscale("log")
    bx.set_yscale("log")
    ax.set_xlabel("simulated time (s)")
    bx.set_xlabel("simulated time (s)")
    ax.set_ylabel("kinetic energy, all particles (J)")
    bx.set_ylabel("slide ratio v_L / (g sin(tilt) t), largest piece")
    ax.set_title("Fig. 7: Ekin vs time; o surging, s quiescent, ^ disintegrated, lines switched (x: switch)",
                 fontsize=8)
    bx.set_title("the class's measure: the largest intact piece against free sliding", fontsize=8)
    ax.legend(fontsize=6, ncol=2)
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


FIG3B_S_MIN = 2     # the fragment analysis' convention: single particles reported apart, not fitted


def surge_spectrum(runs):
    """Final-state fragments of the surging runs (else the switched ones), each run's largest piece left
    out, pooled; the pure power law fitted over s >= FIG3B_S_MIN."""
    surging = [r for r in runs if r["cls"] in ("surging",)] or [r for r in runs if r["cls"] == "switched"]
    sizes = []
    for r in surging:
        s = np.array(r["s"]["fragments"]["sizes"])
        sizes.append(np.sort(s)[:-1])
    if not sizes:
        return None
    s = np.concatenate(sizes)
    if np.count_nonzero(s >= FIG3B_S_MIN) < 2:
        return None
    fit = powerlaw_fit.fit_power_law(s[s >= FIG3B_S_MIN], s_min=FIG3B_S_MIN)
    return {"runs": [r["name"] for r in surging], "sizes": s, "fit": fit, "s_min": FIG3B_S_MIN,
            "singles": int(np.count_nonzero(s == 1))}


def plot_spectrum(spec, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s, fit = spec["sizes"], spec["fit"]
    bd = fragments.log_binned_distribution(s, bins_per_decade=5)
    ok = bd.counts > 0
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    lo_err = np.minimum(bd.err[ok], 0.9 * bd.n[ok])       # (log axis: a Poisson error of one count)
    ax.errorbar(bd.centres[ok], bd.n[ok], yerr=[lo_err, bd.err[ok]], fmt="o", color="k", ms=4,
                label=f"{len(s)} fragments, {len(spec['runs'])} surging runs")
    smin = spec["s_min"]
    ss = np.logspace(np.log10(smin), np.log10(max(s.max(), smin + 1)), 50)
    from scipy.special import zeta
    w = np.count_nonzero(s >= smin) / len(s)      # the fitted pmf is of s >= s_min: scale to all fragments
    for tau, st in ((fit.tau, "-"), (fit.tau - fit.tau_err, ":"), (fit.tau + fit.tau_err, ":")):
        ax.plot(ss, w * ss ** -tau / zeta(tau, smin), st, color="tab:red",
                label=f"ML power law over s >= {smin}: tau = {fit.tau:.2f} +- {fit.tau_err:.2f}" if st == "-" else None)
    t = paper.TAU_SURGE
    ax.plot(ss, w * ss ** -t / zeta(t, smin), "--", color="0.5", label=f"paper: s^-{t:g}")
    ax.text(0.03, 0.03, f"{spec['singles']} of {len(s)} fragments are single particles (not fitted)",
            transform=ax.transAxes, fontsize=7)
    ax.set_ylim(max(ax.get_ylim()[0], 1e-3 * bd.n[ok].min()), None)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("fragment size s (particles)")
    ax.set_ylabel("n(s)")
    ax.set_title("Fig. 3B: fragments of the surging block (final state)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv):
    pos, words = split_argv(argv)
    try:
        kw, _ = params.parse(PARAMS, words)
        if len(pos) != 1:
            raise params.ParamError("SWEEP_DIR", "give one sweep folder")
        sweep = pos[0]
        which = kw["only"].split(",")
        bad = [w for w in which if w not in FIGURES]
        if bad:
            raise params.ParamError("only", f"unknown figure {bad[0]!r} (known: {', '.join(FIGURES)})")
        runs = load_runs(sweep) if os.path.isdir(sweep) else []
        if not runs:
            raise params.ParamError("SWEEP_DIR", f"no complete runs in {sweep}")
    except params.ParamError as e:
        params.fail(e)
    figdir = kw["figdir"]
    os.makedirs(figdir, exist_ok=True)
    runs.sort(key=lambda r: (r["creep"], r["f"], r["seed"]))
    table = []
    for r in runs:
        row = {"run": r["name"], "anchor_fraction": r["f"], "seed": r["seed"], "creep": r["creep"],
               "class": r["cls"], "status": r["status"], "t_sim": r["m"]["t_sim"], "wall_s": r["m"]["wall_s"]}
        if r["s"] is not None:
            cv = r["s"]["com_velocity"]
            row.update(t_switch_s=r["s"]["classification"]["t_switch"],
                       com_v_final_sim_m_s=cv["final_sim_m_per_s"], com_v_final_m_per_day=cv["final_m_per_day"],
                       com_v_last_tenth_m_per_day=cv["last_tenth_m_per_day"], com_displacement_m=cv["displacement_m"],
                       viscous_final=r["s"]["viscous_final"], particles=r["s"]["particles"])
        else:
            row["reason"] = r["m"].get("reason")
        table.append(row)
    done = [r for r in runs if r["s"] is not None]
    # the figures and the critical bracket come from the sweep proper: the creep runs unless the
    # sweep holds more creep-off runs (the others are the comparison lines of Fig. 7)
    n_creep = sum(r["creep"] for r in done)
    creep = n_creep >= len(done) - n_creep
    main_runs = [r for r in done if r["creep"] == creep]
    other = [r for r in done if r["creep"] != creep]
    out = {"runs": table, "sweep_creep": creep, "critical": critical_bracket(main_runs),
           "critical_comparison": critical_bracket(other) if other else None}
    surging = [r for r in main_runs if r["cls"] == "surging"]
    quiet = [r for r in main_runs if r["cls"] == "quiescent"]
    # sweep.json holds every figure's choice and fit whichever figures are drawn: make -j runs one
    # call per figure, and each writes the whole table (atomically), so the last writer loses nothing
    if surging or main_runs:
        r5 = min(surging or main_runs, key=lambda r: (r["f"], r["seed"]))
        out["fig5_run"] = r5["name"]
        if "fig5" in which:
            plot_snapshots(r5, os.path.join(figdir, "fig5_surge.png"),
                           f"Fig. 5: {r5['name']} ({r5['cls']}), anchored fraction of the lower base {r5['f']:g}")
    if quiet or main_runs:
        pool = [r for r in quiet if r["f"] < 1] or quiet or main_runs
        r6 = max(pool, key=lambda r: (r["f"], -r["seed"]))
        out["fig6_run"] = r6["name"]
        if "fig6" in which:
            plot_snapshots(r6, os.path.join(figdir, "fig6_quiescent.png"),
                           f"Fig. 6: {r6['name']} ({r6['cls']}), anchored fraction of the lower base {r6['f']:g}")
    if "fig7" in which:
        plot_ke(runs, os.path.join(figdir, "fig7_kinetic_energy.png"))
    spec = surge_spectrum(main_runs)
    if spec is not None:
        if "fig3b" in which:
            plot_spectrum(spec, os.path.join(figdir, "fig3b_surge_fragments.png"))
        f = spec["fit"]
        out["fig3b"] = {"runs": spec["runs"], "fragments": int(len(spec["sizes"])), "tau": f.tau,
                        "tau_err": f.tau_err, "paper_tau": paper.TAU_SURGE, "s_min": spec["s_min"],
                        "fitted": int(f.n), "singles": spec["singles"]}
    path = kw["out"] or os.path.join(sweep, "sweep.json")
    tmp = f"{path}.{os.getpid()}.tmp"          # (one per process: the four calls may write at once)
    with open(tmp, "w") as fh:
        json.dump(out, fh, indent=1, default=float)
    os.replace(tmp, path)
    print(json.dumps(out["critical"]), file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
