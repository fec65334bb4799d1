"""The page of ``make full-model``: the headline results under issue 16's full model beside the scenes' defaults.

    /usr/bin/python3 analysis/full_model.py [runs=runs/full_model] [out=report/full_model.md] [json=]

Reads the runs of yade_scripts/studies/full_model.py (RUNS/defaults/<case>, RUNS/full/<case>) and writes, per
result, the value under each model against a number from outside the code: the modulus the scene asks of the
assembly and the lattice's Poisson ratio (1/13 shear ratio: 0.3), the failure strain eps_c, Archimedes' draft
rho / rho_w, Glen's n = 3 and the A the runs ask for, the full-Stokes FEM's outline of Fig. 4's block, and each
case's wall time.  Imports no YADE.  A missing or incomplete run is named on the page, not guessed.
"""
import json
import os
import sys

import numpy as np
import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import glen_fit  # noqa: E402
from analysis.run_folder import RunFolder, RunFolderError  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "runs": params.Param("runs", str, "runs/full_model", "-", "folder of the study's runs", "choice"),
    "out": params.Param("out", str, "report/full_model.md", "-", "markdown page (empty: printed only)", "choice"),
    "json": params.Param("json", str, "", "-", "JSON of the numbers (empty: beside the page, .json)", "choice"),
}
MODELS = ("defaults", "full")
NU_LATTICE = 0.3          # the triangular lattice at ks/kn = 1/13 (engines/model/stiffness.py modulus_factor_2d)
E_ASKED = 1e9             # tension.py's E: the modulus asked of the assembly under both models
FIG4_YEARS = (3.0, 5.0, 7.0)


def run(root, model, case):
    """(RunFolder, None) for a complete run, else (None, why)."""
    path = os.path.join(root, model, case)
    try:
        return RunFolder(path).require_complete(), None
    except (RunFolderError, OSError, ValueError) as e:
        return None, str(e).split("\n")[0]


def wall(r):
    return float(r.manifest.get("wall_s", float("nan")))


def glen_common(root):
    """The Glen runs complete under both models (the full model has no mass-scaled rows: the dashpot refuses
    mass scaling), so that both fits rest on the same stresses."""
    have = []
    for m in MODELS:
        d = os.path.join(root, m)
        have.append({x for x in (os.listdir(d) if os.path.isdir(d) else [])
                     if x.startswith("glen2d_") and run(root, m, x)[0] is not None})
    return sorted(have[0] & have[1])


def measure(root):
    """{model: {result: value}} and a list of what is missing."""
    out, missing = {m: {} for m in MODELS}, []
    glen = glen_common(root)
    for m in MODELS:
        d = out[m]
        mods = []
        for s in (1, 2, 3):
            r, why = run(root, m, f"modulus_seed{s}")
            if r is None:
                missing.append(why)
                continue
            mods.append((r.summary["E_measured_Pa"], r.summary["nu_xz"], wall(r)))
        if mods:
            a = np.array(mods)
            d["E_rel"] = [float(x) for x in a[:, 0] / E_ASKED - 1.0]
            d["nu"] = [float(x) for x in a[:, 1]]
            d["modulus_wall_s"] = float(a[:, 2].mean())
        for case, read in (("pull", lambda s: {"eps_fail_rel": s["strain_at_peak"] / s["eps_c_target"] - 1.0,
                                                "peak_stress_Pa": s["peak_stress_Pa"]}),
                           ("float", lambda s: {"draft_rel": s["draft_fraction"] / s["archimedes_fraction"] - 1.0})):
            r, why = run(root, m, case)
            if r is None:
                missing.append(why)
            else:
                d.update(read(r.summary), **{f"{case}_wall_s": wall(r)})
        ok = [os.path.join(root, m, x) for x in glen]
        d_m = os.path.join(root, m)
        missing += [why for x in sorted(os.listdir(d_m) if os.path.isdir(d_m) else []) if x.startswith("glen2d_")
                    for _, why in [run(root, m, x)] if why]
        if len(ok) >= 2:
            rows = glen_fit.load_runs(ok)
            f = glen_fit.fit(rows)
            d["glen"] = {"n": f["n"], "n_err": f["n_err"], "A_rel": f["A_n3"] / rows[0]["A_req"] - 1.0,
                         "runs": len(ok), "wall_s": float(sum(wall(RunFolder(p)) for p in ok))}
        r, why = run(root, m, "fig4")
        # the creep constants the runs used (their manifests): the Glen sweep's melt energy is full, Fig. 4's deviatoric
        creeps = [RunFolder(p).manifest["info"]["creep"] for p in ok[:1]] + ([r.manifest["info"]["creep"]] if r else [])
        used = {c["melt_energy"]: c["lattice_constant_c"] for c in creeps}
        if set(used) == {"full", "deviatoric"}:
            d["creep_c"] = used
        cmp = os.path.join(root, m, "fig4", "compare", "fig4_compare.csv")
        if r is None or not os.path.exists(cmp):
            missing.append(why or f"{cmp}: missing")
        else:
            df = pd.read_csv(cmp)
            d["fig4"] = {f"{t:g}": {k: float(df.loc[(df["t_years"] - t).abs().idxmin(), k])
                                    for k in ("height_diff_pct", "width_diff_pct", "area_error")} for t in FIG4_YEARS}
            d["fig4_wall_s"] = wall(r)
    return out, missing


def cpair(c):
    return f"{c['full']:.2f} / {c['deviatoric']:.2f}"


def pct(x, nd=1):
    return "–" if x is None else f"{100 * x:+.{nd}f} %"


def spread(xs, scale=100.0, unit=" %"):
    a = scale * np.asarray(xs)
    return f"{a.mean():+.1f} ± {a.std(ddof=1) if len(a) > 1 else 0:.1f}{unit}"


def render(res, missing, runs):
    D, F = res["defaults"], res["full"]
    g = lambda d, k, fmt: fmt(d[k]) if k in d else "–"   # noqa: E731
    rows = [
        ("Young's modulus (static, 40 × 20 m, seeds 1–3)", "E asked of the assembly",
         g(D, "E_rel", spread), g(F, "E_rel", spread)),
        ("Poisson ratio ν_xz (same runs)", f"{NU_LATTICE} (lattice, ks/kn = 1/13)",
         g(D, "nu", lambda v: f"{np.mean(v):.3f} ± {np.std(v, ddof=1):.3f}"),
         g(F, "nu", lambda v: f"{np.mean(v):.3f} ± {np.std(v, ddof=1):.3f}")),
        ("failure strain (pull)", "ε_c", g(D, "eps_fail_rel", pct), g(F, "eps_fail_rel", pct)),
        ("draft of a floating block (10 × 10 m)", "Archimedes ρ/ρ_w", g(D, "draft_rel", lambda x: pct(x, 2)),
         g(F, "draft_rel", lambda x: pct(x, 2))),
        (f"Glen's n (2D, the {D.get('glen', {}).get('runs', 0)} stresses both models ran)", "3", g(D, "glen", lambda x: f"{x['n']:.2f} ± {x['n_err']:.2f}"),
         g(F, "glen", lambda x: f"{x['n']:.2f} ± {x['n_err']:.2f}")),
        ("Glen's A at n = 3", "A asked", g(D, "glen", lambda x: pct(x["A_rel"])),
         g(F, "glen", lambda x: pct(x["A_rel"]))),
        ("creep constant c read (2D; melt energy full / deviatoric)", "raw sweep (make calibrate-creep, -porous)",
         g(D, "creep_c", cpair), g(F, "creep_c", cpair)),
    ]
    for t in FIG4_YEARS:
        k = f"{t:g}"
        rows.append((f"Fig. 4 height / base width at {k} yr", "FEM",
                     g(D, "fig4", lambda x: f"{x[k]['height_diff_pct']:+.1f} / {x[k]['width_diff_pct']:+.1f} %"),
                     g(F, "fig4", lambda x: f"{x[k]['height_diff_pct']:+.1f} / {x[k]['width_diff_pct']:+.1f} %")))
    cost = []
    for label, key in (("static modulus (mean of 3)", "modulus_wall_s"), ("pull", "pull_wall_s"),
                       ("floating block", "float_wall_s"), ("Fig. 4 block", "fig4_wall_s")):
        if key in D and key in F:
            cost.append((label, D[key], F[key]))
    if "glen" in D and "glen" in F:
        cost.append(("Glen sweep (2D, sum)", D["glen"]["wall_s"], F["glen"]["wall_s"]))
    lines = ["# The headline results under the full model (issue 16)", "",
             "Generated by `make full-model` (`yade_scripts/studies/full_model.py`, then `analysis/full_model.py`) "
             f"from the runs in `{runs}`. *defaults*: each scene as it stands (local damping; no porosity). *full*: "
             "issue 16's calving model, HiDEM's porosity 0.1 with E raised so that the assembly keeps the scene's "
             "modulus (`data/porosity_modulus.json`), and the paper's C′ = 1e5 N s/m as Eq. 1's dashpot on the whole "
             "relative velocity of touching pairs in place of local damping (the static modulus runs relax with the "
             "scene's local damping under both). No case here breaks a bond by bending, so HiDEM's fracture rule "
             "(the calving scene's) does not enter. The Glen sweep runs its lowest stresses mass-scaled, which the scenes "
             "refuse with the dashpot (it would weaken C′ against the inertia), so both models' Glen fits rest on the "
             "stresses the full model ran. The creep runs read the creep constant c of their porosity: the intact "
             "lattice's (`data/calibration.json`, `make calibrate-creep`) under the defaults, porosity 0.1's "
             "(`data/creep_porosity.json`, `make calibrate-creep-porous`, measured on the raw sweep under this full "
             "model) under the full model. Under both, c was measured on these Glen stresses (in raw mode), so Glen's "
             "A is a consistency check of the calibration; Fig. 4 against the FEM, on which c was not measured, is the "
             "validation. Each number is against one from outside the code.", "",
             "| result | reference | defaults | full model |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    if cost:
        lines += ["", "Wall time of the same runs on one core of the shared machine (the same study, so the ratio "
                  "is the cost of the model):", "", "| runs | defaults (s) | full model (s) | ratio |",
                  "|---|---|---|---|"]
        lines += [f"| {a} | {b:.0f} | {c:.0f} | {c / b:.2f} |" for a, b, c in cost]
    if missing:
        lines += ["", "Missing (not counted above):", ""] + [f"- {m}" for m in missing]
    return "\n".join(lines) + "\n"


def main(argv):
    try:
        kw, _ = params.parse(PARAMS, argv)
    except params.ParamError as e:
        params.fail(e)
    res, missing = measure(kw["runs"])
    page = render(res, missing, kw["runs"])
    if kw["out"]:
        os.makedirs(os.path.dirname(kw["out"]) or ".", exist_ok=True)
        with open(kw["out"], "w") as f:
            f.write(page)
        with open(kw["json"] or os.path.splitext(kw["out"])[0] + ".json", "w") as f:
            json.dump({"results": res, "missing": missing}, f, indent=1)
    print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
