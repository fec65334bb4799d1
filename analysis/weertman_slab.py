r"""Analytic check of gravity-driven spreading: a wide slab on a frictionless bed (no YADE import).

    /usr/bin/python3 analysis/weertman_slab.py md=report/weertman_slab.md fem=1 RUN_DIR ...

Each RUN_DIR is a 2D ``spreading.py`` run of a slab much wider than thick (``data/weertman.table``).
Far from its fronts such a slab stretches uniformly at the exact rate (Weertman 1957, J. Glaciol.
3, 33-38, for a grounded slab on a free-slip bed without water; derived in full in
tests/test_stokes_spreading.py::test_exact_uniformly_spreading_slab):

    u = e x, w = -e z  (incompressible, plane strain), tau_xx = -tau_zz = tau, eps_e = e;
    sigma_zz = -rho g (H - z) (stress-free top);  stress-free ends in the mean,
    int_0^H sigma_xx dz = 2 tau H - rho g H^2 / 2 = 0  =>  tau = rho g H / 4,

        e = A (rho g H / 4)^n,  n = 3,

with H the current thickness (the rate falls as H^3 while the slab thins).

The particle rate in a snapshot interval is the least-squares slope of the horizontal
displacements against position of the particles in the central half of the slab, as a true
(logarithmic) rate ln(1 + slope) / dt; the analytic rate uses the central thickness at the
middle of the interval and the run's own A and bulk density (its mass over its effective
volume).  The thinning rate -d ln H / dt of the central column is reported beside it (it must
equal e for an incompressible slab).

With ``md``, the numbers also go to the .json beside it.  ``fem=1`` also solves the full-Stokes FEM (analysis/fem/, t = 0) on the same slab and reports its
central rate against e: the continuum's own end effects at that width, the reference the particle
error is measured against.  Bad arguments: one line naming the parameter, exit 2.
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, as_argument, parse_command_line, write_page  # noqa: E402
from engines.model.constants import SECONDS_PER_YEAR  # noqa: E402
from engines.run import params  # noqa: E402

GLEN_N = 3.0
STEADY_FROM = 1.0 / 3.0   # fraction of a run's last output time after which its intervals are averaged
#                           (the elastic start has relaxed: 0.1 yr of the 0.3 yr runs)
PARAMS = {
    "md": params.Param("md", str, "", "-", "markdown report (empty: printed only)", "choice"),
    "fem": params.Param("fem", bool, False, "-", "also solve the FEM at t = 0 on each slab", "choice"),
    "cells": params.Param("cells", int, 4, "-", "FEM squares across the height", "choice", lo=1, hi=64),
    "central": params.Param("central", float, 0.5, "-", "fraction of the width around the centre that is fitted",
                            "choice", lo=0, lo_open=True, hi=1),
}


def weertman_rate(A, rho, g, H, n=GLEN_N):
    """e = A (rho g H / 4)^n [1/s] of a slab of thickness H [m] on a free-slip bed."""
    return A * (rho * g * H / 4.0) ** n


def creep_time_ratio(A_raw, E, rho, g, H, W, p_wave_speed):
    """The creep time 1/(A_raw E sigma^2) at sigma = rho g H / 2 (the uniaxial stress of the slab's
    deviator, 2 tau) over the elastic response time W / c_p of the slab's width [-]: the glen_creep
    sweep keeps it above 30 (its block's 16 m / c_p; faster creep is inertia-limited)."""
    sigma = 0.5 * rho * g * H
    return (1.0 / (A_raw * E * sigma ** 2)) / (W / p_wave_speed)


def central_rate(x0, x1, dt):
    """(true strain rate, its standard error) of the horizontal displacements x1 - x0 against x0
    (least squares), over time dt."""
    if len(x0) < 3:
        raise ValueError("fewer than three particles in the central region")
    A = np.vstack([x0, np.ones_like(x0)]).T
    coef, res, *_ = np.linalg.lstsq(A, x1 - x0, rcond=None)
    dof = max(len(x0) - 2, 1)
    s2 = float(res[0]) / dof if len(res) else 0.0
    se = math.sqrt(s2 / np.sum((x0 - x0.mean()) ** 2))
    slope = coef[0]
    return math.log1p(slope) / dt, se / (1.0 + slope) / dt


def column_height(p, mask):
    z, r = p.pos[mask, 2], p.radius[mask]
    return float((z + r).max() - (z - r).min())


def analyse(run, central):
    """Rows (one per snapshot interval) of the particle rate against the analytic one; ``central`` is the
    fitted fraction of the width."""
    par, info = run.params, run.info
    size = info["block_size_effective_m"]
    rho = info["total_mass_kg"] / float(np.prod(size))
    A, g = par["A"], par["g"]
    ratio = par["A"] / par["A_phys"]
    snaps = [run.snapshot(k) for k in range(len(run))]
    times = run.snapshot_times
    p0 = snaps[0]
    order = np.argsort(p0.ids)
    ids = p0.ids[order]
    xc = 0.5 * (p0.pos[:, 0].min() + p0.pos[:, 0].max())
    half = 0.5 * central * size[0]
    rows = []
    for k in range(1, len(snaps)):
        a, b = snaps[k - 1], snaps[k]
        ia, ib = a.index_of(ids), b.index_of(ids)
        xa, xb = a.pos[ia, 0], b.pos[ib, 0]
        inside = np.abs(xa - xc) < half
        dt = times[k] - times[k - 1]
        if dt < 0.01 * times[-1]:     # (the t_end snapshot just after the last requested one)
            continue
        rate, se = central_rate(xa[inside], xb[inside], dt)
        Ha, Hb = column_height(a, ia[inside]), column_height(b, ib[inside])
        e = weertman_rate(A, rho, g, 0.5 * (Ha + Hb))
        rows.append({"t0_yr": times[k - 1] * ratio / SECONDS_PER_YEAR, "t1_yr": times[k] * ratio / SECONDS_PER_YEAR,
                     "rate": rate, "rate_se": se, "thinning": -math.log(Hb / Ha) / dt, "analytic": e,
                     "H_m": 0.5 * (Ha + Hb), "strain": math.exp(rate * dt) - 1.0, "particles": int(inside.sum())})
    creep = info.get("creep", {})
    q = (creep_time_ratio(creep["A_raw"], par["E"], rho, g, size[2], size[0], info["p_wave_speed"])
         if "A_raw" in creep and "p_wave_speed" in info else math.nan)
    return {"name": os.path.basename(os.path.normpath(run.path)), "rho": rho, "A": A, "W": size[0], "H": size[2],
            "A_phys": par["A_phys"], "g": g, "a": par["a"], "relax_volume": par["relax_volume"], "relax_flip": par["relax_flip"],
            "melt_energy": par.get("melt_energy", "full"), "creep_time_ratio": q,
            "t_last_yr": times[-1] * ratio / SECONDS_PER_YEAR, "status": run.status, "rows": rows}


def fem_central_rate(W, H, rho, g, A, cells):
    """The FEM's t = 0 strain rate at the centre of the same slab (least squares of u against x over
    every vertex in the central half of the half-domain) and the analytic rate."""
    from analysis.fem import solver as fs
    st, s = fs.initial_velocity(width=W, height=H, rho=rho, g=g, A=A, cells=cells)
    x = st.mesh.coordinates() * H
    U = st.vertex_velocity() * s["velocity_scale_m_per_s"]
    sel = x[:, 0] < 0.25 * W
    slope = np.polyfit(x[sel, 0], U[sel, 0], 1)[0]
    return float(slope), weertman_rate(A, rho, g, H)


def report(results):
    out = ["| run | a (m) | A (Pa⁻³ s⁻¹) | creep / elastic time | melt energy | volume rule | flips | W × H (m) | "
           "interval (yr) | strain | particle rate (1/s) | thinning rate (1/s) | Weertman e (1/s) | particle / e − 1 "
           "| FEM / e − 1 |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        for row in r["rows"]:
            fem = f"{100 * (r['fem_rate'] / r['fem_e'] - 1):+.1f} %" if "fem_rate" in r else "–"
            out.append(f"| {r['name']} | {r['a']:g} | {r['A']:.2g} | {r['creep_time_ratio']:.2g} | {r['melt_energy']} | "
                       f"{r['relax_volume']} | {r['relax_flip']:g} | "
                       f"{r['W']:.0f} × {r['H']:.1f} | {row['t0_yr']:.4g}–{row['t1_yr']:.4g} | "
                       f"{100 * row['strain']:.2f} % | {row['rate']:.3e} ± {row['rate_se']:.1e} | "
                       f"{row['thinning']:.3e} | {row['analytic']:.3e} | "
                       f"{100 * (row['rate'] / row['analytic'] - 1):+.1f} % | {fem} |")
    out.append("")
    for r in results:
        t_from = STEADY_FROM * r["t_last_yr"]
        late = [row["rate"] / row["analytic"] - 1 for row in r["rows"] if row["t0_yr"] >= 0.99 * t_from]
        if late:
            r["steady_error"] = float(np.mean(late))
            r["steady_from_yr"] = t_from
            out.append(f"- {r['name']} (A = {r['A']:.2g}, creep/elastic time {r['creep_time_ratio']:.2g}, "
                       f"melt energy {r['melt_energy']}, {r['relax_volume']} volume rule, flips {r['relax_flip']:g}): "
                       f"{100 * r['steady_error']:+.1f} % against Weertman's rate from "
                       f"{t_from:.3g} yr on (mean of {len(late)} intervals)"
                       + (f"; the FEM on the same slab {100 * (r['fem_rate'] / r['fem_e'] - 1):+.1f} %."
                          if "fem_rate" in r else "."))
    return "\n".join(out)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "spreading run folder")
        with as_argument("RUN_DIR"):
            results = [analyse(RunFolder(d), opts["central"]) for d in dirs]
    except params.ParamError as e:
        params.fail(e)
    if opts["fem"]:
        solved = {}     # one solve per slab (runs of the same geometry share it)
        for r in results:
            key = tuple(round(x, 9) for x in (r["W"], r["H"], r["rho"], r["g"], r["A_phys"]))
            if key not in solved:
                solved[key] = fem_central_rate(r["W"], r["H"], r["rho"], r["g"], r["A_phys"], opts["cells"])
            r["fem_rate"], r["fem_e"] = solved[key]
    text = report(results)
    print(text)
    if opts["md"]:
        head = ("# Spreading of a wide slab against Weertman's exact rate (`make weertman`)\n\n"
                "A slab much wider than thick on a frictionless bed stretches, away from its fronts, at "
                "e = A (ρ g H / 4)³ (Weertman 1957; derivation in `analysis/weertman_slab.py`). Particle runs: "
                "`data/weertman.table` (`yade_scripts/spreading.py`, only the geometry changed, and the same "
                "slab with the area rule and flips off, then at slower simulated ice and with each melt energy). "
                "Rates are true rates of the central half of the slab; "
                "the FEM column is the full-Stokes solution at t = 0 on the same slab (its own end effects at "
                "this width).\n\n")
        write_page(opts["md"], head, text, doc={"runs": results})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
