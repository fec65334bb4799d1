r"""Gravity-driven spreading of several block shapes against the full-Stokes FEM (no YADE import).

    /usr/bin/python3 analysis/spreading_shapes.py md=report/spreading_shapes.md fig=figures/spreading_shapes.png \
        RUN_DIR ...

Each RUN_DIR is a ``yade_scripts/spreading.py`` run (``data/spreading_shapes.table``) whose comparison with
the FEM on the same block, ``RUN_DIR/compare/fig4_compare.csv``, analysis/spreading_compare.py has
written.  For every run and output time the page gives

* the height and base width against the FEM's (relative difference, as in Fig. 4);
* the area between the two outlines over the block's area;
* the FEM's own thinning 1 - h(t)/h(0), the strain the comparison is at (the figure's abscissa);
* the thinning and the widening against the FEM's: (h(t) - h(0)) / (h_FEM(t) - h_FEM(0)) - 1 and the same
  for the base width, which leave out the lattice's representation error at t = 0 (at small strain the
  relative height error is small whatever the creep rate, the change is not);

and, per run, its shape, particle size, simulated A, the creep engine's median creep/elastic time ratio
(timeseries ``creep_time_ratio``), its status and wall time.  The verdict row per shape takes the finer
particle size's largest |height| and |base width| error over the output times after t = 0 against
GOAL_PCT, and its thinning and widening errors at the last output time.  With ``md`` the numbers also go to the .json
beside it; ``fig``: the errors against the FEM's thinning, one colour per shape, solid at the finer particle size,
dotted for the variants.  Bad arguments: one line naming the parameter,
exit 2.
"""
import math
import os
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, RunFolderError, as_argument, parse_command_line, write_page  # noqa: E402
from engines.model.creep import CREEP_RATIO_CAP  # noqa: E402
from engines.run import params  # noqa: E402

GOAL_PCT = 5.0   # particle against FEM on height and base width at every output time, finer a (issue goal) [%]
PARAMS = {
    "md": params.Param("md", str, "", "-", "markdown report (empty: printed only)", "choice"),
    "fig": params.Param("fig", str, "", "-", "figure of the errors against the FEM's thinning (empty: none)", "choice"),
}


def change_error(series_p, series_f):
    """(x_p(t) - x_p(0)) / (x_f(t) - x_f(0)) - 1 per time (nan at t = 0 or where the FEM does not move) [-]."""
    dp = np.asarray(series_p, float) - float(series_p[0])
    df = np.asarray(series_f, float) - float(series_f[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(df) > 1e-12, dp / df - 1.0, np.nan)


def load(run_dir):
    """One run's entry: shape, settings, cost and its comparison rows (dicts)."""
    rf = RunFolder(run_dir)
    csv = rf.file("compare", "fig4_compare.csv")
    try:
        p = rf.require_params("Lx", "Lz", "a", "E", "A", "melt_energy", "relax_volume", "relax_flip")
    except RunFolderError as e:
        raise params.ParamError("RUN_DIR", str(e)) from None
    if not os.path.exists(csv):
        raise params.ParamError("RUN_DIR", f"{run_dir} has no compare/fig4_compare.csv "
                                           "(run analysis/spreading_compare.py run=RUN_DIR)")
    df = pd.read_csv(csv)
    ratio = float("nan")
    if rf.has_timeseries() and "creep_time_ratio" in rf.timeseries:
        r = rf.timeseries["creep_time_ratio"].to_numpy(float)
        r = r[np.isfinite(r) & (r > 0) & (r < CREEP_RATIO_CAP)]     # the cap: nothing melted yet
        ratio = float(np.median(r)) if len(r) else float("nan")
    dh = change_error(df["height_particle_m"].to_numpy(), df["height_fem_m"].to_numpy())
    dw = change_error(df["base_width_particle_m"].to_numpy(), df["base_width_fem_m"].to_numpy())
    rows = [{"t_years": float(r["t_years"]), "height_pct": float(r["height_diff_pct"]),
             "width_pct": float(r["width_diff_pct"]), "area_error_pct": 100.0 * float(r["area_error"]),
             "thinning_pct": 100.0 * float(dh[i]), "widening_pct": 100.0 * float(dw[i]),
             "height_fem_m": float(r["height_fem_m"]), "base_width_fem_m": float(r["base_width_fem_m"]),
             "fem_thinning_pct": 100.0 * (1.0 - float(r["height_fem_m"]) / float(df["height_fem_m"].iloc[0]))}
            for i, (_, r) in enumerate(df.iterrows())]
    W, H = float(p["Lx"]), float(p["Lz"])
    return {"run": os.path.basename(os.path.normpath(run_dir)), "W_m": W, "H_m": H, "aspect": W / H,
            "settings": settings_label(p), "E": float(p["E"]),
            "a_m": float(p["a"]), "A": float(p["A"]), "status": rf.status, "wall_s": rf.manifest.get("wall_s"),
            "creep_time_ratio_median": ratio, "rows": rows}


def settings_label(p):
    """The run's creep settings in words: melt energy, volume rule, flip margin (from its manifest)."""
    return f"{p['melt_energy']} melt energy, {p['relax_volume']} volume rule, flips {float(p['relax_flip']):g}"


def shape_key(e):
    return f"{e['W_m']:g} x {e['H_m']:g} m"


def verdicts(entries):
    """Per shape and settings: the finer particle size's largest |height| and |base width| error after t = 0."""
    out = []
    for key, st in dict.fromkeys((shape_key(e), e["settings"]) for e in entries):
        mine = [e for e in entries if shape_key(e) == key and e["settings"] == st]
        fine = min(mine, key=lambda e: e["a_m"])
        later = [r for r in fine["rows"] if r["t_years"] > 0]
        if not later:
            continue
        h = max(abs(r["height_pct"]) for r in later)
        w = max(abs(r["width_pct"]) for r in later)
        out.append({"shape": key, "settings": st, "aspect": fine["aspect"], "a_m": fine["a_m"], "t_max_years": later[-1]["t_years"],
                    "height_max_pct": h, "width_max_pct": w, "thinning_last_pct": later[-1]["thinning_pct"],
                    "widening_last_pct": later[-1]["widening_pct"], "status": fine["status"],
                    "within_goal": bool(h <= GOAL_PCT and w <= GOAL_PCT)})
    return out


def fmt(x, spec="+.1f", unit=" %"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:{spec}}{unit}"


def report(entries, found):
    """The page's two tables: every run and output time, then ``found`` (verdicts(entries))."""
    out = ["| run | shape (aspect) | settings | a (m) | E (Pa) | A (Pa⁻³ s⁻¹) | creep/elastic time | status | wall (s) | t (yr) "
           "| FEM thinning | height | base width | area between / area | thinning | widening |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in entries:
        for r in e["rows"]:
            out.append(f"| {e['run']} | {shape_key(e)} ({e['aspect']:.1f}) | {e['settings']} | {e['a_m']:g} | {e['E']:.2g} | {e['A']:.3g} | "
                       f"{fmt(e['creep_time_ratio_median'], '.1f', '')} | {e['status']} | "
                       f"{fmt(e['wall_s'], '.0f', '')} | {r['t_years']:g} | {r['fem_thinning_pct']:.1f} % | {fmt(r['height_pct'])} | "
                       f"{fmt(r['width_pct'])} | {fmt(r['area_error_pct'], '.1f')} | {fmt(r['thinning_pct'], '+.0f')} | "
                       f"{fmt(r['widening_pct'], '+.0f')} |")
    out += ["", f"Per shape, at its finer particle size, the largest error after t = 0 (goal: {GOAL_PCT:g} % on both):", "",
            "| shape | settings | aspect | a (m) | to (yr) | height | base width | thinning at the end | widening at the end "
            "| status | within goal |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v in found:
        out.append(f"| {v['shape']} | {v['settings']} | {v['aspect']:.1f} | {v['a_m']:g} | {v['t_max_years']:g} | {v['height_max_pct']:.1f} % | "
                   f"{v['width_max_pct']:.1f} % | {fmt(v['thinning_last_pct'], '+.0f')} | {fmt(v['widening_last_pct'], '+.0f')} | "
                   f"{v['status']} | {'yes' if v['within_goal'] else 'no'} |")
    return "\n".join(out)


def main_settings(entries):
    """The settings most runs share (the study's; the others are variants)."""
    labels = [e["settings"] for e in entries]
    return max(dict.fromkeys(labels), key=labels.count)


def plot(entries, path):
    main = main_settings(entries)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8))
    keys = list(dict.fromkeys(shape_key(e) for e in entries))
    colours = {k: c for k, c in zip(keys, plt.rcParams["axes.prop_cycle"].by_key()["color"])}
    a_fine = {k: min(e["a_m"] for e in entries if shape_key(e) == k) for k in keys}
    panels = (("height_pct", "height vs FEM (%)"), ("width_pct", "base width vs FEM (%)"),
              ("thinning_pct", "thinning vs FEM (%)"), ("widening_pct", "widening vs FEM (%)"))
    for ax, (col, label) in zip(axes, panels):
        for e in entries:
            t = [r["fem_thinning_pct"] for r in e["rows"]]
            y = [r[col] for r in e["rows"]]
            fine = e["a_m"] == a_fine[shape_key(e)]
            style = ("o-" if fine else "s--") if e["settings"] == main else "x:"
            ax.plot(t, y, style, color=colours[shape_key(e)], ms=4, alpha=1.0 if e["settings"] == main else 0.5,
                    label=f"{shape_key(e)}, a = {e['a_m']:g} m" if e["settings"] == main else None)
        if col in ("height_pct", "width_pct"):
            ax.axhspan(-GOAL_PCT, GOAL_PCT, color="0.9", zorder=0)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("FEM thinning 1 - h(t)/h(0) (%)")
        ax.set_title(label, fontsize=10)
    if any(e["settings"] != main for e in entries):
        axes[0].plot([], [], "x:", color="0.5", label="variants (report table)")
    axes[0].legend(fontsize=6)
    fig.suptitle(f"Block shapes against the full-Stokes FEM (make spreading-shapes): {main}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "spreading.py run folder")
        with as_argument("RUN_DIR"):
            entries = [load(d) for d in dirs]
    except params.ParamError as e:
        params.fail(e)
    found = verdicts(entries)
    text = report(entries, found)
    print(text)
    if opts["fig"]:
        plot(entries, opts["fig"])
    if opts["md"]:
        head = ("# Spreading of three block shapes against the FEM (`make spreading-shapes`)\n\n"
                "Each run is `yade_scripts/spreading.py` with the settings shown; the simulated E and A follow one rule "
                "each (`data/spreading_shapes.table`). "
                "`analysis/spreading_compare.py` compares every snapshot with the full-Stokes FEM on the same "
                "block. Height and base width are relative to the FEM's; thinning and widening compare the "
                "changes since t = 0, which the lattice's representation of the block at t = 0 does not enter.\n\n")
        write_page(opts["md"], head, text, fig=opts["fig"] or None,
                   doc={"goal_pct": GOAL_PCT, "main_settings": main_settings(entries), "runs": entries, "verdicts": found})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
