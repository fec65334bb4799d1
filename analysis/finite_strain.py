"""Glen's A at finite strain, scheme by scheme (no YADE import).

    /usr/bin/python3 analysis/finite_strain.py md=report/finite_strain.md fig=FIG.png RUN_DIR ...

Each RUN_DIR is a 2D glen_creep run (complete, or stopped as unstable: its windows up to the stop
are kept and the reason reported) in uniaxial compression (data/finite_strain.table:
the same block and load under each finite-strain scheme).  The vertical strain |eps_zz| is cut
into windows; in each, the true (logarithmic) strain rates d ln(1 + eps)/dt are least-squares
slopes, their standard error the scatter of the slopes of four sub-windows, and the stress the
true one: the top carries a constant force, so sigma = sigma_nominal / (1 + eps_xx) (the width
grows as 1 + eps_xx); J = (1 + eps_xx)(1 + eps_zz) is the core's area ratio (1 for ice).  With
tau_e = sigma/2 and eps_e_rate = |rate_zz - rate_xx|/2 (2D, as glen_creep.py), A = eps_e_rate / tau_e^3 is compared with the requested A (the lattice constant
of data/calibration.json is measured on the small-strain linear scheme) and with the linear
scheme's in the same window, which is the machinery-off reference.
Bad arguments: one line naming the parameter, exit 2.
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, RunFolderError, as_argument, parse_command_line, write_page  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "md": params.Param("md", str, "", "-", "markdown report (empty: printed only)", "choice"),
    "fig": params.Param("fig", str, "", "-", "figure: A / A_requested against strain (empty: not drawn)", "choice"),
    "windows": params.Param("windows", list, [0.002, 0.02, 0.05, 0.1, 0.15, 0.2], "-",
                            "edges of the |eps_zz| windows", "choice", lo=0, hi=1),
}
REFERENCE = "linear"      # the scheme without area rule or flips (with the run's melt energy)


def energy_prefix(p):
    """'' for the paper's melt energy (runs from before melt_energy existed used it), else 'deviatoric '."""
    e = p.get("melt_energy", "full")
    return "" if e == "full" else f"{e} "


def scheme(p):
    """A short name of a run's finite-strain scheme from its parameters (melt energy first unless full)."""
    default = {k: params.REGISTRY[k].default for k in ("relax_volume", "relax_flip", "local_damping",
                                                          "damp_gravity", "refreeze_rate")}
    get = lambda k: p.get(k, default[k])  # noqa: E731
    name = energy_prefix(p) + get("relax_volume") + ("_flip" if get("relax_flip") else "")
    if any(get(k) != default[k] for k in ("local_damping", "damp_gravity", "refreeze_rate")):
        name += f" (damping {p.get('local_damping')}, refreeze {p.get('refreeze_rate')} 1/s)"
    return name


def slope_err(t, y, parts=4):
    s = np.polyfit(t, y, 1)[0]
    sub = [np.polyfit(a, b, 1)[0] for a, b in zip(np.array_split(t, parts), np.array_split(y, parts)) if len(a) > 2]
    return float(s), (float(np.std(sub, ddof=1) / math.sqrt(len(sub))) if len(sub) > 1 else float("nan"))


def windows_of(run, edges):
    """One dict per window of the run: strain range, A / A_requested - 1 and its error, rows."""
    p = run.params
    if run.manifest["parameters"].get("dim", {}).get("value", 2) != 2:
        raise RunFolderError(f"run {run.path} is not 2D")
    ts = run.timeseries
    t, exx, ezz = ts["t"].to_numpy(), ts["eps_xx"].to_numpy(), ts["eps_zz"].to_numpy()
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (np.abs(ezz) >= lo) & (np.abs(ezz) < hi)
        if m.sum() < 12:
            continue
        rz, ez = slope_err(t[m], np.log1p(ezz[m]))
        rx, ex = slope_err(t[m], np.log1p(exx[m]))
        rate, err = abs(rz - rx) / 2.0, math.hypot(ez, ex) / 2.0
        tau = float(np.mean(p["stress"] / (1.0 + exx[m]))) / 2.0
        A = rate / tau ** 3
        J = float(np.mean((1.0 + exx[m]) * (1.0 + ezz[m])))     # area ratio of the core (ice: 1)
        out.append({"lo": lo, "hi": hi, "rows": int(m.sum()), "A": A, "A_err": err / tau ** 3, "J": J,
                    "rel": A / p["A"] - 1.0, "rel_err": err / tau ** 3 / p["A"]})
    return out


def load(dirs, edges):
    """{scheme: (run, windows)}.  A run that stopped as unstable is kept with the windows it
    reached (its reason goes in the report); one still running or never started is an error."""
    runs = {}
    for d in dirs:
        run = RunFolder(d)
        if run.status != "failed":
            run.require_complete()
        try:
            runs[scheme(run.params)] = (run, windows_of(run, edges))
        except KeyError as e:
            raise RunFolderError(f"run {d} is not a glen_creep run (no {e.args[0]!r})") from None
    return runs


def report(runs):
    lines = ["| scheme | window of -eps_zz | A / A_requested - 1 | vs linear scheme (same melt energy), same window "
             "| core area ratio J | rows |", "|---|---|---|---|---|---|"]
    for name, (run, ws) in runs.items():
        ref_name = energy_prefix(run.params) + REFERENCE
        ref = runs.get(ref_name)
        refw = {(w["lo"], w["hi"]): w for w in ref[1]} if ref else {}
        if run.status == "failed":
            lines.append(f"| {name} | stopped: {run.manifest.get('reason')} | – | – | – | – |")
        for w in ws:
            r = refw.get((w["lo"], w["hi"]))
            vs = "–"
            if r is not None and name != ref_name:
                q = (1 + w["rel"]) / (1 + r["rel"]) - 1
                qe = math.hypot(w["rel_err"] / (1 + w["rel"]), r["rel_err"] / (1 + r["rel"])) * (1 + q)
                vs = f"{100 * q:+.1f} ± {100 * qe:.1f} %"
            lines.append(f"| {name} | {w['lo']:g}–{w['hi']:g} | {100 * w['rel']:+.1f} ± {100 * w['rel_err']:.1f} % "
                         f"| {vs} | {w['J']:.4f} | {w['rows']} |")
    return "\n".join(lines)


def plot(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, (run, ws) in runs.items():
        x = [0.5 * (w["lo"] + w["hi"]) for w in ws]
        ax.errorbar(x, [1 + w["rel"] for w in ws], yerr=[w["rel_err"] for w in ws], marker="o", capsize=3,
                    label=name)
    ax.axhline(1.0, color="0.5", ls=":")
    ax.set_xlabel("vertical strain |eps_zz| (window centre)")
    ax.set_ylabel("measured A / requested A")
    ax.set_title("Creep rate at finite strain (2D uniaxial compression, true stress)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "glen_creep run folder")
        edges = sorted(float(x) for x in opts["windows"])
        if len(edges) < 2:
            raise params.ParamError("windows", "give at least two edges")
        with as_argument("RUN_DIR"):
            runs = load(dirs, edges)
    except params.ParamError as e:
        params.fail(e)
    text = report(runs)
    print(text)
    if opts["md"]:
        head = ("# Creep rate at finite strain (`make finite-strain`)\n\n"
                "2D block 16 m x 16 m in uniaxial compression, sigma = 3e6 Pa nominal (true stress used), "
                "A = 8e-22 Pa^-3 s^-1 requested, one seed per scheme (data/finite_strain.table; "
                "method: analysis/finite_strain.py).\n\n")
        write_page(opts["md"], head, text, fig=opts["fig"] or None)
    if opts["fig"]:
        plot(runs, opts["fig"])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
