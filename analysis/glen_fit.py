"""Fit Glen's law to creep runs and plot it (no YADE import).

    /usr/bin/python3 analysis/glen_fit.py out=FIT.json fig=FIG.png [calibrate=1] RUN_DIR ...

Each RUN_DIR is a complete glen_creep output (summary.json, manifest.json).  For each
dimension, a weighted least-squares fit of log(eps_e_dot) = log(A) + n log(tau_e)
(weights from the runs' strain-rate errors) gives n and A with standard errors;
A is also given at n fixed to 3.  ``calibrate=1`` updates the creep lattice
constant c in data/calibration.json from raw-mode runs: c = A_measured / A_raw
(geometric mean over the runs, at n = 3; all runs must have creep_mode=raw).
Bad arguments: one line naming the parameter, exit 2, before anything is written.
"""
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, RunFolderError, as_argument, parse_command_line  # noqa: E402
from engines.run import params  # noqa: E402

CREEP_POROSITY_NOTE = ("c = A_measured / A_raw of the melt/refreeze engine on a lattice with a fraction `porosity` of "
                       "its bonds broken at start, per dimension and melt energy (keys as data/calibration.json's creep "
                       "section), measured in raw mode (A_raw = 2e-20) by yade_scripts/glen_creep.py under the calving "
                       "scene's full model (E raised by data/porosity_modulus.json's factor, the dashpot C' in place "
                       "of local damping), over the sweep's stresses that run without mass scaling. Regenerate: make "
                       "calibrate-creep-porous.")

PARAMS = {
    "out": params.Param("out", str, "", "-", "JSON file of the fits per dimension (empty: not written)", "choice"),
    "fig": params.Param("fig", str, "", "-", "figure of the strain rates and fits (empty: not drawn)", "choice"),
    "calibrate": params.Param("calibrate", bool, False, "-", "update the creep lattice constant c in "
                              "data/calibration.json from raw-mode runs", "make calibrate-creep"),
    "source": params.Param("source", str, "make calibrate-creep", "-", "what the calibration entry names as its "
                           "source", "choice"),
}


def load_runs(dirs):
    """One row per complete glen_creep run: run, dim, tau [Pa], rate [1/s], err, A_req, A_raw, mode,
    K, wall_s, max_lambda_dt.  Raises RunFolderError for a missing or incomplete run."""
    rows = []
    for d in dirs:
        run = RunFolder(d).require_complete()
        m, s, p = run.manifest, run.summary, run.params
        try:
            rows.append({"run": d, "dim": p["dim"], "tau": s["tau_e_Pa"], "rate": s["eps_e_rate_per_s"],
                         "err": s["eps_e_rate_err"], "A_req": s["A_requested"], "A_raw": s["A_raw"],
                         "mode": p["creep_mode"], "K": p["melt_period"], "energy": p.get("melt_energy", "full"),
                         "porosity": p.get("porosity", 0.0),
                         "damping": (f"dashpot C'={p['contact_damping']:g} {p.get('dashpot_mode', 'normal')}"
                                     if p.get("dashpot") else f"local damping {m['info'].get('local_damping', 0):.3g}"),
                         "wall_s": m["wall_s"], "max_lambda_dt": s.get("max_lambda_dt")})
        except KeyError as e:
            raise RunFolderError(f"run {d} is not a glen_creep run (no {e.args[0]!r})") from None
    return rows


def fit(rows):
    """Weighted fit of log rate vs log tau: dict(n, n_err, A, A_rel_err, A_n3, A_n3_rel_err, chi2_dof)."""
    x = np.log([r["tau"] for r in rows])
    y = np.log([r["rate"] for r in rows])
    sig = np.array([max(r["err"] / r["rate"], 1e-3) for r in rows])
    w = 1.0 / sig ** 2
    X = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    beta = cov @ X.T @ (w * y)
    res = y - X @ beta
    dof = max(1, len(x) - 2)
    chi2 = float((w * res ** 2).sum() / dof)
    cov = cov * max(1.0, chi2)          # inflate the errors when the scatter exceeds them
    lnA3 = float(np.sum(w * (y - 3 * x)) / w.sum())
    lnA3_err = math.sqrt(1.0 / w.sum() * max(1.0, float((w * (y - 3 * x - lnA3) ** 2).sum() / max(1, len(x) - 1))))
    return {"n": float(beta[1]), "n_err": float(math.sqrt(cov[1, 1])), "A": float(math.exp(beta[0])),
            "A_rel_err": float(math.sqrt(cov[0, 0])), "A_n3": math.exp(lnA3), "A_n3_rel_err": lnA3_err,
            "chi2_dof": chi2, "points": len(x)}


def plot(groups, fits, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for (dim, rows), mk in zip(sorted(groups.items()), ("o", "s")):
        f = fits[dim]
        tau = np.array([r["tau"] for r in rows])
        rate = np.array([r["rate"] for r in rows])
        err = np.array([r["err"] for r in rows])
        ax.errorbar(tau, rate, yerr=err, fmt=mk, ms=6, capsize=3,
                    label=f"{dim}D particles: n = {f['n']:.2f} ± {f['n_err']:.2f}")
        t = np.geomspace(tau.min() / 1.3, tau.max() * 1.3, 20)
        A = rows[0]["A_req"]
        ax.plot(t, A * t ** 3, "k--" if dim == 2 else "k:", lw=1,
                label=fr"$A\tau_e^3$, A = {A:.1e} Pa$^{{-3}}$ s$^{{-1}}$" if dim == 2 else None)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"effective stress $\tau_e$ (Pa)")
    ax.set_ylabel(r"effective strain rate $\dot\varepsilon_e$ (s$^{-1}$)")
    ax.set_title("Glen's law from melting/refreezing bonds (uniaxial compression)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path, dpi=120)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "glen_creep run folder")
        with as_argument("RUN_DIR"):
            rows = load_runs(dirs)
        if opts["calibrate"] and any(r["mode"] != "raw" for r in rows):
            raise params.ParamError("calibrate", "needs runs with creep_mode=raw")
        if opts["calibrate"] and len({r["energy"] for r in rows}) > 1:
            raise params.ParamError("calibrate", "needs runs of one melt_energy")
        if opts["calibrate"] and len({r["porosity"] for r in rows}) > 1:
            raise params.ParamError("calibrate", "needs runs of one porosity")
    except params.ParamError as e:
        params.fail(e)
    groups = {}
    for r in rows:
        groups.setdefault(r["dim"], []).append(r)
    fits, result = {}, {}
    for dim, g in sorted(groups.items()):
        f = fit(g)
        f["A_requested"] = g[0]["A_req"]
        f["A_rel_error"] = f["A_n3"] / g[0]["A_req"] - 1.0
        f["c_measured"] = float(np.exp(np.mean([math.log(r["rate"] / r["tau"] ** 3 / r["A_raw"]) for r in g])))
        f["runs"] = g
        fits[dim] = f
        result[f"{dim}d"] = f
        print(f"{dim}D: n = {f['n']:.3f} ± {f['n_err']:.3f}, A(n=3) = {f['A_n3']:.3e} "
              f"({100 * f['A_rel_error']:+.1f} % of {f['A_requested']:.2e}), c = {f['c_measured']:.3f}")
    if opts["out"]:
        with open(opts["out"], "w") as fh:
            json.dump(result, fh, indent=1)
    if opts["fig"]:
        plot(groups, fits, opts["fig"])
    if opts["calibrate"]:
        from engines.model import calibration
        before = calibration.load().get("creep", {})
        creep = dict(before)
        for dim, f in fits.items():
            r0 = f["runs"][0]
            row = {"c": f["c_measured"], "source": opts["source"] + ": " + ", ".join(
                f"tau={r['tau']:.3g} Pa c={r['rate'] / r['tau'] ** 3 / r['A_raw']:.3f}" for r in f["runs"])}
            if calibration.creep_porous(r0["porosity"]):
                calibration.update_creep_porosity(
                    calibration.creep_key(dim, r0["energy"]),
                    {"porosity": r0["porosity"], "damping": r0["damping"], "n": f["n"], "n_err": f["n_err"], **row},
                    CREEP_POROSITY_NOTE)
            else:
                creep[calibration.creep_key(dim, r0["energy"])] = row
        if creep != before:
            calibration.update("creep", creep)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
