"""Strain-rate error against the melt period K and wall time (no YADE import).

    /usr/bin/python3 analysis/creep_k_plot.py out=TABLE.csv fig=FIG.png RUN_DIR ...

Each RUN_DIR is a complete glen_creep output, at a fixed melt period K (``melt_lambda_dt=0``) or
with the adaptive one (``melt_lambda_dt`` = theta > 0; its K is the mean, steps / passes).  The
fixed run with the smallest K is the reference; the error of each run is its Glen effective
strain rate relative to the reference's, with the reference's standard error shown as the noise
floor.  The
creep engine's own cost is the wall time per pass times the passes, also given as a
fraction of the run's wall time.  Prints a markdown table; ``out`` writes it as CSV,
``fig`` draws it.  Bad arguments: one line naming the parameter, exit 2.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, RunFolderError, as_argument, parse_command_line  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "out": params.Param("out", str, "", "-", "CSV table of the K study (empty: not written)", "choice"),
    "fig": params.Param("fig", str, "", "-", "figure: error against K and against wall time (empty: not drawn)",
                        "choice"),
}
COLUMNS = ["K", "theta", "max_lambda_dt", "rate", "err", "rel_error", "wall_s", "engine_fraction"]


def load_rows(dirs):
    """One row per run (K, rate, err, wall_s, steps, max_lambda_dt, pass_s, passes, rel_error,
    engine_fraction), sorted by K; the smallest K is the reference.  Raises RunFolderError."""
    rows = []
    for d in dirs:
        run = RunFolder(d).require_complete()
        m, s = run.manifest, run.summary
        try:
            K = run.params["melt_period"]
            theta = run.params.get("melt_lambda_dt", 0.0) or 0.0
            passes = s.get("creep_passes", m["steps"] // K)
            rows.append({"K": K if not theta else m["steps"] / max(1, passes), "theta": theta,
                         "rate": s["eps_e_rate_per_s"],
                         "err": s["eps_e_rate_err"], "wall_s": m["wall_s"], "steps": m["steps"],
                         "max_lambda_dt": s["max_lambda_dt"], "pass_s": s["creep_pass_wall_s"],
                         "passes": passes})
        except KeyError as e:
            raise RunFolderError(f"run {d} is not a glen_creep run (no {e.args[0]!r})") from None
    rows.sort(key=lambda r: (r["theta"] > 0, r["theta"], r["K"]))
    if rows[0]["theta"] > 0:
        raise RunFolderError("the runs include no fixed-K run (melt_lambda_dt=0) to be the reference")
    ref = rows[0]
    for r in rows:
        r["rel_error"] = r["rate"] / ref["rate"] - 1.0
        r["engine_fraction"] = r["pass_s"] * r["passes"] / r["wall_s"]
    return rows


def write_csv(rows, path):
    with open(path, "w") as f:
        f.write(",".join(COLUMNS) + "\n")
        for r in rows:
            f.write(",".join(repr(r[c]) for c in COLUMNS) + "\n")


def table(rows):
    """The markdown table of the rows (reference first)."""
    ref = rows[0]
    lines = ["| K | max lambda K dt | strain rate (1/s) | error vs K=%d | wall (s) | creep engine share |" % ref["K"],
             "|---|---|---|---|---|---|"]
    for r in rows:
        k = f"{r['K']}" if not r["theta"] else f"adaptive, theta = {r['theta']:g} (mean K {r['K']:.0f})"
        lines.append(f"| {k} | {r['max_lambda_dt']:.3f} | {r['rate']:.3e} ± {r['err']:.1e} | "
                     f"{100 * r['rel_error']:+.1f} % | {r['wall_s']:.1f} | {100 * r['engine_fraction']:.0f} % |")
    return "\n".join(lines)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ref = rows[0]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    noise = ref["err"] / ref["rate"]
    fixed = [r for r in rows[1:] if not r["theta"]]
    adapt = [r for r in rows if r["theta"]]
    for group, style, label in ((fixed, "o-", "fixed K"), (adapt, "s--", "adaptive K (theta)")):
        if not group:
            continue
        K = np.array([r["K"] for r in group])
        e = np.abs([r["rel_error"] for r in group])
        w = np.array([r["wall_s"] for r in group])
        ax[0].loglog(K, e, style, label=label)
        ax[1].loglog(w, e, style, label=label)
        for r, x, y in zip(group, w, e):
            ax[1].annotate(f"K={r['K']}" if not r["theta"] else f"θ={r['theta']:g}", (x, y), fontsize=7,
                           xytext=(3, 3), textcoords="offset points")
    ax[0].axhline(noise, color="0.5", ls=":", label="noise of the reference")
    ax[0].set_xlabel("melt period K (steps; adaptive: mean)")
    ax[0].set_ylabel("|strain-rate error| vs K = %d" % ref["K"])
    ax[0].legend(fontsize=8)
    ax[1].axhline(noise, color="0.5", ls=":")
    ax[1].set_xlabel("wall time (s)")
    ax[1].set_ylabel("|strain-rate error|")
    fig.suptitle("Creep engine: error against melt period and cost (2D, sigma = 3e5 Pa, A = 8e-20 calibrated)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "glen_creep run folder")
        with as_argument("RUN_DIR"):
            rows = load_rows(dirs)
    except params.ParamError as e:
        params.fail(e)
    if opts["out"]:
        write_csv(rows, opts["out"])
    print(table(rows))
    if opts["fig"]:
        plot(rows, opts["fig"])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
