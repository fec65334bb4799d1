r"""Surge probability against the anchored fraction, the phase of each slope run, Fig. 3B's fit, surge speed.

    /usr/bin/python3 analysis/surge_probability.py SWEEP_DIR [SWEEP_DIR ...] [report=report/surge_study.md]
                     [figdir=figures] [conf=0.95] [ratio=0.1] [ratio_alt=0.025] [bootstrap=400] [long=DIR,...]

Reads the creep runs of yade_scripts/slope.py in the given folders (runs/slope, data/slope_anchors.table;
runs/slope_seeds, data/slope_seeds.table) and writes report/surge_study.md, its numbers as
report/surge_study.json, and figures/surge_probability.png.  No YADE.  ``long`` folders (make slope-long: runs
continued from their t_end checkpoint) are reported apart, with their phase traces, and not counted.

Phase measure.  The paper's Fig. 7 tells a *surge* (the entire block slides down the slope) from a
*quiescent* block (only its front fractures and flows).  On the frictionless bed the calved front keeps
accelerating, so the total kinetic energy and the mass fraction above a fixed speed also count debris.
The measure here is the block itself: the largest fragment of each snapshot (connected component of the
intact bonds, analysis/fragments.py), its centre-of-mass velocity v_L downslope and its kinetic energy
E_L; the dimensionless ``slide ratio``

.. math::  r(t) = v_L(t) / (g \sin\theta \, t),

the speed of the largest piece against that of a block sliding freely from rest (r = 1 without damping).
A snapshot is *sliding* when r >= ``ratio``.  A run is ``surging`` when every snapshot after t = 0 slides,
``quiescent`` when its last one does not, ``switched`` when an earlier one does not and the last one
does; ``disintegrated`` when its largest piece ends under a tenth of the block (slope_classify): no block is
left, its mass goes downslope as debris.  P(surge | f) counts every run that does not stay quiescent.

Statistics (pure functions, tested on synthetic data): :func:`clopper_pearson` (exact binomial interval),
:func:`fit_logistic` (maximum likelihood of P(surge | f) = 1 / (1 + exp((f - f50) / w)), w > 0, with a
profile-likelihood interval for f50 that stays defined when the classes are completely separated, where
the maximum-likelihood f50 is any point of the gap), :func:`ks_power_law` and :func:`bootstrap_gof` (a
Kolmogorov-Smirnov goodness-of-fit test of a discrete power law with a parametric bootstrap, Clauset,
Shalizi & Newman 2009).
"""
import json
import os
import sys

import numpy as np
from scipy import special, stats

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import fragments, powerlaw_fit, slope_classify  # noqa: E402
from analysis.run_folder import split_argv, subruns  # noqa: E402
from engines.model import paper  # noqa: E402
from engines.run import params  # noqa: E402

SECONDS_PER_DAY = 86400.0
PARAMS = {
    "report": params.Param("report", str, "report/surge_study.md", "-", "the report (its numbers: same name, .json)",
                           "make surge-study"),
    "figdir": params.Param("figdir", str, "figures", "-", "folder of surge_probability.png", "Makefile FIG"),
    "conf": params.Param("conf", float, 0.95, "-", "confidence level of every interval", "choice", lo=0.5, hi=0.999),
    "ratio": params.Param("ratio", float, 0.1, "-", "slide ratio r = v_L / (g sin(tilt) t) from which the largest "
                          "fragment counts as sliding", "choice (inside the gap between the classes, see report)",
                          lo=0, lo_open=True, hi=1),
    "long": params.Param("long", str, "", "-", "comma-separated folders of runs continued past t_end (restart=1 "
                         "with a larger t_end, complete or stopped): their phase traces, not counted in P(surge | f)",
                         "choice"),
    "ratio_alt": params.Param("ratio_alt", float, 0.025, "-", "a second slide-ratio threshold, for the "
                              "sensitivity of P(surge | f)", "choice (between the quiescent and the partly sliding "
                              "runs, see report)", lo=0, lo_open=True, hi=1),
    "bootstrap": params.Param("bootstrap", int, 400, "-", "parametric bootstrap samples of the power-law "
                              "goodness-of-fit test", "choice (p to about +-0.025)", lo=10, hi=100000),
}
# parameters that differ between the runs of one sweep by design
SWEPT = ("out", "seed", "anchor_fraction")


# ------------------------------------------------------------------ statistics
def clopper_pearson(k, n, conf=0.95):
    """Exact (Clopper-Pearson) two-sided interval (lo, hi) of a binomial probability from k successes in n
    trials: lo = Beta quantile (1-conf)/2 of (k, n-k+1), hi = quantile (1+conf)/2 of (k+1, n-k); lo = 0 for
    k = 0 and hi = 1 for k = n."""
    k, n = int(k), int(n)
    if n < 1 or not 0 <= k <= n:
        raise ValueError("need n >= 1 and 0 <= k <= n")
    a = 1.0 - conf
    lo = 0.0 if k == 0 else float(stats.beta.ppf(a / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1 - a / 2, k + 1, n - k))
    return lo, hi


def _loglik(c, lw, xu, k, n):
    """Binomial log-likelihood (without the constant binomial coefficients) of k successes in n trials at
    the distinct values xu under P = 1/(1 + exp((x - c)/w)), w = exp(lw); c and lw broadcast (arrays)."""
    z = (xu - np.asarray(c)[..., None]) / np.exp(np.asarray(lw))[..., None]
    # log P = -log(1 + e^z), log(1 - P) = z - log(1 + e^z)
    return np.sum((n - k) * z - n * np.logaddexp(0.0, z), axis=-1)


def _profile(cs, xu, k, n, lw_lo, lw_hi, iters=80):
    """max over ln w in [lw_lo, lw_hi] of the log-likelihood at each f50 in ``cs`` (golden-section search,
    all at once: the log-likelihood is concave in 1/w for fixed f50, so unimodal in ln w); returns
    (loglik, ln w) arrays."""
    cs = np.atleast_1d(np.asarray(cs, float))
    g = (np.sqrt(5) - 1) / 2
    a, b = np.full(cs.shape, lw_lo), np.full(cs.shape, lw_hi)
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = _loglik(cs, x1, xu, k, n), _loglik(cs, x2, xu, k, n)
    for _ in range(iters):
        left = f1 >= f2                       # the maximum lies in [a, x2]
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x2n = np.where(left, x1, a + g * (b - a))
        x1n = np.where(left, b - g * (b - a), x2)
        f2n = np.where(left, f1, np.nan)
        f1n = np.where(left, np.nan, f2)
        x1, x2 = x1n, x2n
        need1, need2 = np.isnan(f1n), np.isnan(f2n)
        f1 = np.where(need1, _loglik(cs, x1, xu, k, n), f1n)
        f2 = np.where(need2, _loglik(cs, x2, xu, k, n), f2n)
    lw = np.where(f1 >= f2, x1, x2)
    ll = np.maximum(f1, f2)
    for end in (lw_lo, lw_hi):                # (the search does not evaluate the ends)
        le = _loglik(cs, np.full(cs.shape, end), xu, k, n)
        lw = np.where(le > ll, end, lw)
        ll = np.maximum(ll, le)
    return ll, lw


def fit_logistic(x, y, conf=0.95, grid=1201):
    """Maximum-likelihood fit of P(y = 1 | x) = 1 / (1 + exp((x - f50) / w)), w > 0 (a probability falling
    with x), to 0/1 outcomes y at the values x.

    f50 is profiled on ``grid`` points over [min x - span, max x + span] (span = the range of x), w
    maximised for each within [1e-4 span, 10 span]; the interval is {f50 : 2 (lnL_max - lnL_prof(f50)) <=
    chi2_1 quantile at ``conf``}.  Returns a dict: f50, w, loglik, ci (lo, hi; None where it reaches the
    end of the grid), separated (True when every y = 1 lies below every y = 0: a step then fits every
    outcome and the ML f50 is any point of ``gap``, reported as its midpoint), gap ((largest x with
    y = 1, smallest x with y = 0) or None), n, n_surge."""
    x = np.asarray(x, float)
    y = np.asarray(y, int)
    if x.shape != y.shape or x.ndim != 1 or x.size < 2:
        raise ValueError("x and y must be 1-D of the same length >= 2")
    if not set(np.unique(y)) <= {0, 1}:
        raise ValueError("y must be 0 or 1")
    if y.min() == y.max():
        raise ValueError("need outcomes of both kinds to locate f50")
    span = float(x.max() - x.min())
    if span <= 0:
        raise ValueError("need at least two distinct x")
    xu, inv = np.unique(x, return_inverse=True)
    n = np.bincount(inv).astype(float)
    k = np.bincount(inv, weights=y).astype(float)
    lw_lo, lw_hi = np.log(1e-4 * span), np.log(10 * span)
    cs = np.linspace(x.min() - span, x.max() + span, grid)
    ll, _ = _profile(cs, xu, k, n, lw_lo, lw_hi)
    j = int(np.argmax(ll))
    # refine the maximum between the neighbouring grid points
    fine = np.linspace(cs[max(j - 1, 0)], cs[min(j + 1, grid - 1)], 201)
    llf, lwf = _profile(fine, xu, k, n, lw_lo, lw_hi)
    i = int(np.argmax(llf))
    f50, llmax, w = float(fine[i]), float(llf[i]), float(np.exp(lwf[i]))
    llmax = max(llmax, float(ll.max()))
    cut = stats.chi2.ppf(conf, 1) / 2
    inside = np.nonzero(llmax - ll <= cut)[0]
    ci_lo = None if inside[0] == 0 else _edge(cs, ll, llmax - cut, inside[0] - 1, inside[0])
    ci_hi = None if inside[-1] == grid - 1 else _edge(cs, ll, llmax - cut, inside[-1], inside[-1] + 1)
    pos, neg = x[y == 1], x[y == 0]
    separated = bool(pos.max() < neg.min())
    gap = (float(pos.max()), float(neg.min())) if separated else None
    if separated:
        f50, w = 0.5 * (gap[0] + gap[1]), float(np.exp(lw_lo))
    return {"f50": f50, "w": w, "loglik": llmax, "ci": (ci_lo, ci_hi), "conf": conf,
            "separated": separated, "gap": gap, "n": int(x.size), "n_surge": int(y.sum())}


def _edge(cs, ll, level, i, j):
    """x where the profile crosses ``level`` between grid points i (one side) and j (the other), linear."""
    a, b = ll[i] - level, ll[j] - level
    if a == b:
        return float(cs[j])
    return float(cs[i] + (cs[j] - cs[i]) * a / (a - b))


def power_law_cdf(s, tau, s_min):
    """P(S <= s) of the discrete power law P(s) = s^-tau / zeta(tau, s_min), s >= s_min (integers)."""
    s = np.asarray(s, float)
    return 1.0 - special.zeta(tau, s + 1) / special.zeta(tau, s_min)


def ks_power_law(sizes, tau, s_min):
    """Kolmogorov-Smirnov distance between the sizes >= s_min and the discrete power law (tau, s_min)."""
    s = np.sort(np.asarray(sizes, float))
    s = s[s >= s_min]
    u, cnt = np.unique(s, return_counts=True)
    emp = np.cumsum(cnt) / s.size
    model = power_law_cdf(u, tau, s_min)
    below = np.concatenate([[0.0], emp[:-1]])            # empirical CDF just below each value
    model_below = power_law_cdf(u - 1, tau, s_min)
    return float(max(np.max(np.abs(emp - model)), np.max(np.abs(below - model_below))))


def bootstrap_gof(sizes, s_min, n_boot=400, rng=1):
    """Goodness of fit of a discrete power law to the sizes >= s_min: the fitted tau
    (powerlaw_fit.fit_power_law), the KS distance D, and p = fraction of ``n_boot`` samples of the fitted
    law (same size, refitted) with a larger distance.  p < 0.1 rejects the power law (Clauset et al.)."""
    s = np.asarray(sizes)
    s = s[s >= s_min]
    fit = powerlaw_fit.fit_power_law(s, s_min=s_min)
    d = ks_power_law(s, fit.tau, s_min)
    draws = powerlaw_fit.sample_eq2(fit.tau, np.inf, s.size * int(n_boot), s_min=s_min, rng=rng)
    ds = []
    for b in draws.reshape(int(n_boot), s.size):
        try:
            fb = powerlaw_fit.fit_power_law(b, s_min=s_min)
        except ValueError:           # a sample of one distinct size: no fit, distance of the law itself
            ds.append(ks_power_law(b, fit.tau, s_min))
            continue
        ds.append(ks_power_law(b, fb.tau, s_min))
    ds = np.asarray(ds)
    return {"tau": fit.tau, "tau_err": fit.tau_err, "ks": d, "p_value": float(np.mean(ds >= d)), "n_boot": int(n_boot),
            "n": int(s.size)}


# ------------------------------------------------------------------ the runs
def phase_trace(rf):
    """Per snapshot of a slope run folder: t, largest fragment (particles, kg), its centre-of-mass velocity
    downslope v_L (m/s), its kinetic energy E_L and the total E_tot of all particles (J, translational),
    the slide ratio r = v_L / (g sin(tilt) t) (None at t = 0), and the same for the particles that started
    over the top anchor (the first anchor_top metres of the block): v_A, r_A."""
    p = rf.params
    g_par = p["g"] * np.sin(p["tilt"])
    rows = []
    s0 = rf.snapshot(0)
    top = s0.ids[s0.pos[:, 0] - (s0.pos[:, 0].min() - 0.5 * p["a"]) < p["anchor_top"]]
    for k in range(len(rf)):
        sn = rf.snapshot(k)
        it = sn.index_of(top)
        v_a = float((sn.mass[it] * sn.vel[it, 0]).sum() / sn.mass[it].sum())
        fr = fragments.fragments_of(sn)
        j = int(np.argmax(fr.counts))
        m = fr.labels == j
        mass = sn.mass[m]
        v = (mass[:, None] * sn.vel[m]).sum(0) / mass.sum()
        e = 0.5 * sn.mass * (sn.vel ** 2).sum(1)
        t = rf.snapshot_time(k)
        rows.append({"t": t, "largest": int(fr.counts[j]), "largest_kg": float(mass.sum()), "v_L": float(v[0]),
                     "E_L": float(e[m].sum()), "E_tot": float(e.sum()),
                     "r": float(v[0] / (g_par * t)) if t > 0 else None,
                     "v_A": v_a, "r_A": float(v_a / (g_par * t)) if t > 0 else None})
    return rows


def classify_phase(trace, ratio):
    """surging / switched / quiescent / disintegrated from a phase_trace (see the module docstring), and the
    first snapshot time of the final sliding stretch (None if it does not end sliding), or for a block whose
    largest piece ends below slope_classify.DISINTEGRATED_FRACTION of the first snapshot's, the first
    snapshot below it."""
    r = [row["r"] for row in trace if row["r"] is not None]
    t = [row["t"] for row in trace if row["r"] is not None]
    if not r:
        raise ValueError("need a snapshot after t = 0")
    if "largest" in trace[0]:
        t_dis = slope_classify.disintegration_time([row["t"] for row in trace], [row["largest"] for row in trace],
                                                   trace[0]["largest"])
        if t_dis is not None:
            return "disintegrated", t_dis
    slide = [x >= ratio for x in r]
    if not slide[-1]:
        return "quiescent", None
    k = len(slide) - 1
    while k > 0 and slide[k - 1]:
        k -= 1
    return ("surging" if k == 0 else "switched"), t[k]


def load(folders):
    """The complete creep runs of the folders: dicts name, folder, rf, p, f, seed, old (the mobile-mass
    class), trace, Ekin_end (timeseries, J), summary."""
    runs = []
    for folder in folders:
        for rf in subruns(folder):
            if rf.status != "complete" or not rf.params.get("creep"):
                continue
            ts = rf.timeseries
            old = slope_classify.classify_run(ts["t"], ts["mobile"], slope_classify.MOBILE_THRESHOLD)
            runs.append({"name": os.path.basename(rf.path), "folder": folder, "rf": rf, "p": rf.params,
                         "f": float(rf.params["anchor_fraction"]), "seed": int(rf.params["seed"]),
                         "old": old["class"], "old_t_switch": old["t_switch"], "trace": phase_trace(rf),
                         "Ekin_end": float(ts["Ekin"].iloc[-1]), "ts": ts, "summary": rf.summary,
                         "wall_s": float(rf.manifest.get("wall_s", np.nan))})
    return runs


def parameter_check(runs):
    """Parameters that differ between the runs other than SWEPT ones: {name: sorted values}; and those present
    in only some manifests: {name: values where present}."""
    keys = set().union(*(r["p"] for r in runs))
    differ, partial = {}, {}
    for k in sorted(keys - set(SWEPT)):
        vals = [json.dumps(r["p"][k]) for r in runs if k in r["p"]]
        if len(vals) < len(runs):
            partial[k] = sorted(set(vals))
        elif len(set(vals)) > 1:
            differ[k] = sorted(set(vals))
    return differ, partial


def spectrum(runs, conf, n_boot):
    """Fig. 3B conventions on the pooled final-state sizes of ``runs``: each run's largest fragment apart,
    single particles counted apart, fits over s >= 2 (and s >= 1 for comparison), with tests."""
    pooled, largest, per_run = [], [], []
    for r in runs:
        s = np.sort(np.asarray(r["summary"]["fragments"]["sizes"]))
        largest.append(int(s[-1]))
        pooled.append(s[:-1])
        per_run.append({"run": r["name"], "fragments": int(s.size), "largest": int(s[-1]),
                        "singles": int(np.count_nonzero(s == 1))})
    s = np.concatenate(pooled)
    z = stats.norm.ppf(0.5 + conf / 2)
    out = {"runs": per_run, "fragments_without_largest": int(s.size), "largest": largest,
           "singles": int(np.count_nonzero(s == 1)), "s_max_debris": int(s.max()), "fits": {}}
    for s_min in (1, 2):
        ss = s[s >= s_min]
        pl = powerlaw_fit.fit_power_law(ss, s_min=s_min)
        e2 = powerlaw_fit.fit_eq2(ss, s_min=s_min)
        e23 = powerlaw_fit.fit_eq2(ss, tau=paper.TAU_SURGE, s_min=s_min)
        row = {"n": int(ss.size), "decades": float(np.log10(ss.max() / s_min)), "s_max": int(ss.max()),
               "power_law": {"tau": pl.tau, "tau_err": pl.tau_err, "ci": (pl.tau - z * pl.tau_err, pl.tau + z * pl.tau_err),
                             "z_vs_paper": (pl.tau - paper.TAU_SURGE) / pl.tau_err},
               "eq2_free": {"model": e2.model, "tau": e2.tau, "tau_err": e2.tau_err, "s0": e2.s0}}
        if e2.model == "eq2":
            row["lr_power_law_vs_eq2"] = powerlaw_fit.likelihood_ratio_test(pl, e2, boundary=True)
        if e2.n_params > e23.n_params:
            row["lr_tau_paper_vs_eq2"] = {**powerlaw_fit.likelihood_ratio_test(e23, e2), "restricted": e23.model}
        # tau = 2.3 against the free power law: 2 (lnL(tau_hat) - lnL(2.3)) ~ chi2_1
        ll23 = -ss.size * (paper.TAU_SURGE * np.log(ss).mean() + np.log(special.zeta(paper.TAU_SURGE, s_min)))
        stat = max(0.0, 2 * (pl.loglik - ll23))
        row["lr_tau_paper_vs_power_law"] = {"statistic": float(stat), "dof": 1, "p_value": float(stats.chi2.sf(stat, 1))}
        row["gof"] = bootstrap_gof(ss, s_min, n_boot=n_boot)
        out["fits"][str(s_min)] = row
    return out


def speeds(runs, cls):
    """Surge speed of the runs classed surging: COM of all particles (timeseries) and of the largest fragment
    (last snapshot), in simulated m/s and in m/day under the scene's mapping (t_phys = t_sim A/A_phys,
    yade_scripts/slope.py summarize) and the paper's (1 simulated s = 1 day, paper Sect. 3)."""
    rows = []
    for r in runs:
        if cls[r["name"]][0] != "surging":
            continue
        scale = r["p"]["A"] / r["p"]["A_phys"]
        ts = r["ts"]
        v_com = float(ts["vx_com"].iloc[-1])
        v_l = r["trace"][-1]["v_L"]
        to_day = SECONDS_PER_DAY / scale
        k5 = np.nonzero(ts["vx_com"].to_numpy() * to_day >= 5.0)[0]
        rows.append({"run": r["name"], "scale_A_over_A_phys": scale, "v_com_sim": v_com, "v_L_sim": v_l,
                     "v_com_m_per_day": v_com * to_day, "v_L_m_per_day": v_l * to_day,
                     "v_com_m_per_day_paper_mapping": v_com, "v_L_m_per_day_paper_mapping": v_l,
                     "t_end_sim_s": float(ts["t"].iloc[-1]), "t_end_days": float(ts["t"].iloc[-1]) * scale / SECONDS_PER_DAY,
                     "t_com_reaches_5_m_per_day_sim_s": float(ts["t"].iloc[k5[0]]) if k5.size else None,
                     "t_com_reaches_5_m_per_s_sim_s": float(ts["t"].iloc[np.nonzero(ts["vx_com"].to_numpy() >= 5.0)[0][0]])
                     if (ts["vx_com"] >= 5.0).any() else None,
                     "a_L_last_quarter_m_s2": (r["trace"][-1]["v_L"] - r["trace"][-2]["v_L"])
                     / (r["trace"][-1]["t"] - r["trace"][-2]["t"]),
                     "g_sin_tilt": r["p"]["g"] * np.sin(r["p"]["tilt"])})
    return rows


def study(folders, conf=0.95, ratio=0.1, n_boot=400, ratio_alt=0.025):
    """Every number of the report, as a dict."""
    runs = load(folders)
    if not runs:
        raise ValueError(f"no complete creep runs in {folders}")
    runs.sort(key=lambda r: (r["f"], r["seed"]))
    differ, partial = parameter_check(runs)
    if len({r["name"] for r in runs}) < len(runs):
        raise ValueError("two runs of the same name in the folders")
    cls = {}
    for r in runs:
        cls[r["name"]] = classify_phase(r["trace"], ratio)
    table = []
    for r in runs:
        last = r["trace"][-1]
        table.append({"run": r["name"], "folder": r["folder"], "f": r["f"], "seed": r["seed"], "old_class": r["old"],
                      "old_t_switch": r["old_t_switch"], "new_class": cls[r["name"]][0],
                      "new_t_slide": cls[r["name"]][1], "r_trace": [row["r"] for row in r["trace"][1:]],
                      "t_snap": [row["t"] for row in r["trace"]], "v_L": [row["v_L"] for row in r["trace"]],
                      "E_L": [row["E_L"] for row in r["trace"]], "E_tot": [row["E_tot"] for row in r["trace"]],
                      "r_A_trace": [row["r_A"] for row in r["trace"][1:]],
                      "largest": [row["largest"] for row in r["trace"]],
                      "Ekin_end_J": r["Ekin_end"], "debris_share_end": 1 - last["E_L"] / last["E_tot"],
                      "wall_s": r["wall_s"]})
    # separation at each snapshot time, by measure: smallest surging value / largest other value
    sep = []
    n_snap = min(len(r["trace"]) for r in runs)
    surge_names = {r["name"] for r in runs if cls[r["name"]][0] == "surging"}
    for k in range(1, n_snap):
        row = {"t": runs[0]["trace"][k]["t"]}
        for q in ("r", "E_L", "E_tot"):
            a = [r["trace"][k][q] for r in runs if r["name"] in surge_names]
            b = [r["trace"][k][q] for r in runs if r["name"] not in surge_names]
            row[q] = {"surging_min": min(a) if a else None, "others_max": max(b) if b else None,
                      "ratio": (min(a) / max(b)) if a and b else None}
        sep.append(row)
    # P(surge | f) by either classification
    prob = {}
    cls_alt = {r["name"]: classify_phase(r["trace"], ratio_alt) for r in runs}
    for key, isurge in (("new", lambda r: cls[r["name"]][0] != "quiescent"),
                        ("new_alt", lambda r: cls_alt[r["name"]][0] != "quiescent"),
                        ("old", lambda r: r["old"] != "quiescent")):
        per_f = []
        for f in sorted({r["f"] for r in runs}):
            rs = [r for r in runs if r["f"] == f]
            k = sum(isurge(r) for r in rs)
            per_f.append({"f": f, "n": len(rs), "surge": k, "ci": clopper_pearson(k, len(rs), conf),
                          "seeds": sorted(r["seed"] for r in rs)})
        x = np.array([r["f"] for r in runs])
        y = np.array([int(isurge(r)) for r in runs])
        fit = fit_logistic(x, y, conf) if 0 < y.sum() < y.size else None
        # bracket: the largest f with a surge, the smallest f from which no run surges; pooled intervals beyond
        quiet_from = None
        for q in reversed(per_f):
            if q["surge"]:
                break
            quiet_from = q["f"]
        last = max((q["f"] for q in per_f if q["surge"]), default=None)
        br = {"last_with_a_surge": last, "no_surge_from": quiet_from}
        if quiet_from is not None:
            n_q = sum(q["n"] for q in per_f if q["f"] >= quiet_from)
            br["pooled_from"] = {"n": n_q, "surge": 0, "ci": clopper_pearson(0, n_q, conf)}
        if last is not None:
            lo_runs = [q for q in per_f if q["f"] <= last]
            br["pooled_up_to"] = {"n": sum(q["n"] for q in lo_runs), "surge": sum(q["surge"] for q in lo_runs),
                                  "ci": clopper_pearson(sum(q["surge"] for q in lo_runs), sum(q["n"] for q in lo_runs),
                                                        conf)}
        prob[key] = {"per_f": per_f, "logistic": fit, "bracket": br}
    # the thresholds that give the same classes as ``ratio`` (log grid)
    grid = np.logspace(-3, 0, 601)
    same = [all(classify_phase(r["trace"], g)[0] == cls[r["name"]][0] for r in runs) for g in grid]
    j = int(np.argmin(np.abs(np.log(grid / ratio))))
    lo = hi = j
    while lo > 0 and same[lo - 1]:
        lo -= 1
    while hi < len(grid) - 1 and same[hi + 1]:
        hi += 1
    ratio_range = (float(grid[lo]), float(grid[hi])) if same[j] else None
    # each measure at t_end per class, old and new
    by_class = {}
    for key, get in (("old", lambda r: r["old"]), ("new", lambda r: cls[r["name"]][0])):
        by_class[key] = {}
        for c in ("surging", "switched", "quiescent", "disintegrated"):
            rs = [r for r in runs if get(r) == c]
            if not rs:
                continue
            q = {"runs": len(rs), "f": sorted({r["f"] for r in rs})}
            for name, val in (("Ekin_end_J", lambda r: r["Ekin_end"]), ("E_L_end_J", lambda r: r["trace"][-1]["E_L"]),
                              ("v_L_end_m_s", lambda r: r["trace"][-1]["v_L"]), ("r_end", lambda r: r["trace"][-1]["r"]),
                              ("debris_share_end", lambda r: 1 - r["trace"][-1]["E_L"] / r["trace"][-1]["E_tot"])):
                v = [val(r) for r in rs]
                q[name] = (float(min(v)), float(max(v)))
            by_class[key][c] = q
    cross = {}
    for r in runs:
        kk = f"{r['old']} -> {cls[r['name']][0]}"
        cross[kk] = cross.get(kk, 0) + 1
    surging_runs = [r for r in runs if cls[r["name"]][0] == "surging"]
    spec = spectrum(surging_runs, conf, n_boot) if surging_runs else None
    return {"folders": list(folders), "conf": conf, "ratio": ratio, "ratio_alt": ratio_alt, "ratio_same_classes": ratio_range,
            "by_class": by_class, "old_to_new": cross, "runs": table, "separation": sep,
            "probability": prob, "fig3b": spec, "speeds": speeds(runs, cls),
            "parameters_differ": differ, "parameters_partial": partial,
            "cost": {"wall_s_mean": float(np.nanmean([r["wall_s"] for r in runs])),
                     "by_folder": {fd: [r["wall_s"] for r in runs if r["folder"] == fd] for fd in folders}}}, runs


# ------------------------------------------------------------------ output
def plot(res, runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
    ax = axes[0]
    for key, mk, col, lab in (("new", "o", "k", "largest fragment slides (r >= %g)" % res["ratio"]),
                              ("old", "s", "tab:orange", "mobile mass fraction > 0.25 (old)")):
        pf = res["probability"][key]["per_f"]
        f = np.array([p["f"] for p in pf])
        ph = np.array([p["surge"] / p["n"] for p in pf])
        lo = np.array([p["ci"][0] for p in pf])
        hi = np.array([p["ci"][1] for p in pf])
        ax.errorbar(f, ph, yerr=[ph - lo, hi - ph], fmt=mk, color=col, mfc="none" if key == "old" else col,
                    ms=9 if key == "old" else 5, capsize=3, label=lab, clip_on=False)
        fit = res["probability"][key]["logistic"]
        if fit is not None:
            ff = np.linspace(0, max(f), 400)
            ax.plot(ff, 1 / (1 + np.exp(np.clip((ff - fit["f50"]) / fit["w"], -700, 700))), "-", color=col, lw=1)
            lo_c, hi_c = fit["ci"]
            ax.axvspan(lo_c if lo_c is not None else 0, hi_c if hi_c is not None else max(f), color=col, alpha=0.08)
    for p in res["probability"]["new"]["per_f"]:
        ax.text(p["f"], -0.12, f"{p['surge']}/{p['n']}", ha="center", fontsize=7)
    ax.set_ylim(-0.17, 1.08)
    ax.set_xscale("function", functions=(lambda v: np.sqrt(np.clip(v, 0, None)), np.square))
    ax.set_xlim(0, 1.02)
    ax.set_xticks([0, 0.05, 0.1, 0.2, 0.4, 0.6, 1.0])
    ax.set_xlabel("anchored fraction f of the lower base (square-root axis)")
    ax.set_ylabel("P(surge | f)")
    ax.set_title(f"surge probability, {res['conf']:.0%} Clopper-Pearson bars,\nlogistic fit and f50 interval (band)",
                 fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    fr = sorted({r["f"] for r in runs})
    cmap = plt.get_cmap("viridis")
    for r in runs:
        c = cmap(fr.index(r["f"]) / max(1, len(fr) - 1))
        t = [row["t"] for row in r["trace"]]
        axes[1].plot(r["ts"]["t"], r["ts"]["Ekin"], "-", color=c, lw=0.6, alpha=0.6)
        axes[1].plot(t[1:], [row["E_L"] for row in r["trace"]][1:], "o-", color=c, ms=3, lw=1)
        axes[2].plot(t[1:], [row["r"] for row in r["trace"]][1:], "o-", color=c, ms=3, lw=1)
    for q in res.get("long_runs") or []:
        t = [row["t"] for row in q["trace"][1:]]
        axes[2].plot(t, [row["r"] for row in q["trace"][1:]], "x--", color="tab:red", ms=4, lw=0.8)
        axes[2].text(t[-1], q["trace"][-1]["r"], f" f={q['f']:g} s{q['seed']}\n continued", fontsize=6,
                     color="tab:red", va="center")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("simulated time (s)")
    axes[1].set_ylabel("J")
    axes[1].set_title("Ekin of all particles (thin lines, Fig. 7) and of the\nlargest fragment (dots, snapshots)",
                      fontsize=9)
    axes[2].axhline(res["ratio"], color="0.4", ls=":")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("simulated time (s)")
    axes[2].set_ylabel("r = v_L / (g sin(tilt) t)")
    axes[2].set_title("slide ratio of the largest fragment (dotted: threshold;\nred: runs continued past t_end)",
                      fontsize=9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, len(fr) - 1))
    cb = fig.colorbar(sm, ax=axes[2], ticks=range(len(fr)))
    cb.ax.set_yticklabels([f"{f:g}" for f in fr])
    cb.set_label("f")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _g(x, d=3):
    return "-" if x is None else f"{x:.{d}g}"


def _ci(ci, d=3):
    return "(" + ", ".join("open" if c is None else f"{c:.{d}g}" for c in ci) + ")"


def markdown(res):
    c = res["conf"]
    L = ["# Surge study: P(surge | f), phase measure, Fig. 3B fit, surge speed", "",
         "Generated by `make surge-study` (analysis/surge_probability.py) from the complete creep runs in "
         + ", ".join(f"`{f}`" for f in res["folders"]) + f"; every interval at {c:.0%}.", ""]
    d, p = res["parameters_differ"], res["parameters_partial"]
    L += ["## Runs", "",
          "Parameters other than out, seed and anchor_fraction that differ between the runs: "
          + (", ".join(f"{k} {v}" for k, v in d.items()) if d else "none") + ".  Present in some manifests only "
          "(added to the scene after the older runs): " + (", ".join(f"{k} = {'/'.join(v)}" for k, v in p.items())
                                                          if p else "none") + ".", "",
          f"Cost: mean wall time {res['cost']['wall_s_mean']:.0f} s per run; per folder: "
          + "; ".join(f"{k}: " + ", ".join(f"{w:.0f}" for w in v) + " s" for k, v in res["cost"]["by_folder"].items()),
          ""]
    L += ["## Phase measure", "",
          "The largest fragment (intact-bond component) of each snapshot: its downslope centre-of-mass speed v_L "
          "and its kinetic energy E_L; slide ratio r = v_L / (g sin(tilt) t), 1 for a block sliding freely from "
          f"rest; r_A: the same for the particles that started over the top anchor (the block's upper "
          f"anchor_top metres; not split by fragmentation).  Sliding: r >= {res['ratio']:g}.  Old class: mobile mass fraction (speed > surge_speed = 0.5 m/s) "
          "> 0.25 (analysis/slope_classify.py).", "",
          "| run | f | seed | old class (t_switch s) | new class | r at snapshots | r_A at snapshots | v_L end (m/s) | "
          "E_L end (J) | Ekin end, all (J) | debris share of Ekin end |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        L.append(f"| {r['run']} | {r['f']:g} | {r['seed']} | {r['old_class']}"
                 + (f" ({r['old_t_switch']:.1f})" if r["old_t_switch"] else "") + f" | {r['new_class']} | "
                 + ", ".join(f"{x:.3f}" for x in r["r_trace"]) + " | " + ", ".join(f"{x:.3f}" for x in r["r_A_trace"])
                 + f" | {r['v_L'][-1]:.3g} | {r['E_L'][-1]:.3g} | "
                 f"{r['Ekin_end_J']:.3g} | {r['debris_share_end']:.3f} |")
    rr = res["ratio_same_classes"]
    L += ["", "Every threshold in " + (f"[{rr[0]:.3g}, {rr[1]:.3g}]" if rr else "(none)") + " of the slide ratio "
          "gives these classes (log grid 1e-3..1).  Old class -> new class: "
          + ", ".join(f"{k}: {v}" for k, v in sorted(res["old_to_new"].items())) + ".", "",
          "Per class, ranges at t_end (min - max):", "",
          "| classification | class | runs | f | Ekin all (J) | E_L (J) | v_L (m/s) | r | debris share of Ekin |",
          "|---|---|---|---|---|---|---|---|---|"]
    for key in ("old", "new"):
        for c, q in res["by_class"][key].items():
            L.append(f"| {key} | {c} | {q['runs']} | {','.join(f'{x:g}' for x in q['f'])} | "
                     + " | ".join(f"{q[n][0]:.3g} - {q[n][1]:.3g}" for n in
                                  ("Ekin_end_J", "E_L_end_J", "v_L_end_m_s", "r_end", "debris_share_end")) + " |")
    L += ["", "Separation at each snapshot time: smallest value among the surging runs / largest among the others "
          "(> 1: a threshold separates them).", "",
          "| t (s) | r: surging min / others max | E_L: surging min / others max (J) | E_tot: surging min / others max (J) |",
          "|---|---|---|---|"]
    for s in res["separation"]:
        L.append(f"| {s['t']:.2f} | " + " | ".join(
            f"{_g(s[q]['surging_min'])} / {_g(s[q]['others_max'])} = {_g(s[q]['ratio'])}" for q in ("r", "E_L", "E_tot"))
            + " |")
    L += ["", "## P(surge | f)", ""]
    for key, title in (("new", f"largest fragment slides at t_end or the block disintegrates (surging, switched or "
                               f"disintegrated, r >= {res['ratio']:g})"),
                       ("new_alt", f"the same with the lower threshold r >= {res['ratio_alt']:g} (sensitivity)"),
                       ("old", "old classification (surging or switched by the mobile mass fraction)")):
        pr = res["probability"][key]
        L += [f"**{title}**", "", "| f | runs | seeds | surges | P | exact interval |", "|---|---|---|---|---|---|"]
        for q in pr["per_f"]:
            L.append(f"| {q['f']:g} | {q['n']} | {','.join(map(str, q['seeds']))} | {q['surge']} | "
                     f"{q['surge'] / q['n']:.2f} | {_ci(q['ci'])} |")
        br = pr["bracket"]
        L += ["", f"Bracket of the transition: (last f with a surge, first f from which none surges] = "
              f"({_g(br['last_with_a_surge'])}, {_g(br['no_surge_from'])}]"
              + (f"; pooled over f >= {br['no_surge_from']:g}: {br['pooled_from']['surge']}/{br['pooled_from']['n']}"
                 f" surges, P in {_ci(br['pooled_from']['ci'])}" if "pooled_from" in br else "")
              + (f"; pooled over f <= {br['last_with_a_surge']:g}: {br['pooled_up_to']['surge']}/"
                 f"{br['pooled_up_to']['n']}, P in {_ci(br['pooled_up_to']['ci'])}" if "pooled_up_to" in br else "")
              + "."]
        fit = pr["logistic"]
        if fit is None:
            L += ["", "Logistic fit: not defined (outcomes of one kind only).", ""]
        elif fit["separated"]:
            L += ["", f"Logistic fit P = 1/(1 + exp((f - f50)/w)): the classes are completely separated (every run "
                  f"at f <= {fit['gap'][0]:g} surges, none at f >= {fit['gap'][1]:g}): the ML f50 is any point of "
                  f"({fit['gap'][0]:g}, {fit['gap'][1]:g}) with w -> 0; profile-likelihood interval of f50: "
                  f"{_ci(fit['ci'])} ({fit['n']} runs, {fit['n_surge']} surges).", ""]
        else:
            L += ["", f"Logistic fit P = 1/(1 + exp((f - f50)/w)): f50 = {fit['f50']:.3f}, w = {fit['w']:.3g}, "
                  f"profile-likelihood interval of f50 {_ci(fit['ci'])} ({fit['n']} runs, {fit['n_surge']} surges).", ""]
    sp = res["fig3b"]
    if sp:
        L += ["## Fig. 3B: fragments of the surging runs (final state)", "",
              f"Runs: {', '.join(r['run'] for r in sp['runs'])}; per run (fragments, largest, single particles): "
              + "; ".join(f"{r['run']}: {r['fragments']}, {r['largest']}, {r['singles']}" for r in sp["runs"]) + ".  "
              f"Pooled without each run's largest: {sp['fragments_without_largest']} fragments, {sp['singles']} of "
              f"them single particles, largest debris piece {sp['s_max_debris']} particles.", "",
              f"| s_min | n | decades | tau (power law) +- se | z vs {paper.TAU_SURGE} | LR tau={paper.TAU_SURGE} vs free "
              "power law: p | free Eq. 2 | LR power law vs Eq. 2: p | KS D | bootstrap GOF p |",
              "|---|---|---|---|---|---|---|---|---|---|"]
        for s_min, f in sp["fits"].items():
            e2 = f["eq2_free"]
            e2s = "power law (s0 = inf)" if e2["model"] == "power_law" else f"tau {e2['tau']:.2f}, s0 {e2['s0']:.3g}"
            lr = f.get("lr_power_law_vs_eq2")
            L.append(f"| {s_min} | {f['n']} | {f['decades']:.2f} | {f['power_law']['tau']:.2f} +- "
                     f"{f['power_law']['tau_err']:.2f} | {f['power_law']['z_vs_paper']:.1f} | "
                     f"{f['lr_tau_paper_vs_power_law']['p_value']:.2g} | {e2s} | "
                     f"{'-' if lr is None else format(lr['p_value'], '.2g')} | {f['gof']['ks']:.3f} | "
                     f"{f['gof']['p_value']:.3f} ({f['gof']['n_boot']}) |")
        L += ["", "Convention: s >= 2 without the largest fragment (s >= 1 for comparison with fig3b in sweep.json).  "
              "GOF: KS distance to the fitted discrete power law, p from a parametric bootstrap (refitted); "
              "p < 0.1 rejects it.", ""]
    L += ["## Surge speed", "",
          "Mapping (yade_scripts/slope.py summarize, parameters A and A_phys of engines/run/params.py): physical time "
          "= simulated time x A / A_phys, so v [m/day] = v_sim [m/s] x 86400 / (A / A_phys).  The paper (Sect. 3) "
          "maps 1 simulated s to about 1 day (A about 1e5 x real ice), i.e. v [m/day] = v_sim [m/s].", "",
          "| run | A/A_phys | COM v end (m/s sim) | m/day (scene) | m/day (paper's 1 s = 1 d) | v_L end m/day (scene) | "
          "a_L last quarter (m/s^2) / g sin(tilt) | t_end (days, scene) | COM reaches 5 m/day (scene) at t_sim | "
          "COM reaches 5 m/s sim at |", "|---|---|---|---|---|---|---|---|---|---|"]
    for s in res["speeds"]:
        L.append(f"| {s['run']} | {s['scale_A_over_A_phys']:.4g} | {s['v_com_sim']:.2f} | {s['v_com_m_per_day']:.2f} | "
                 f"{s['v_com_m_per_day_paper_mapping']:.2f} | {s['v_L_m_per_day']:.2f} | "
                 f"{s['a_L_last_quarter_m_s2']:.2f} / {s['g_sin_tilt']:.2f} | {s['t_end_days']:.1f} | "
                 f"{_g(s['t_com_reaches_5_m_per_day_sim_s'])} s | {_g(s['t_com_reaches_5_m_per_s_sim_s'])} s |")
    L += ["", "Paper: roughly 5 m/day.  The surging block still accelerates at t_end, so its speed grows with t_end.", ""]
    return "\n".join(L)


def long_runs(folders, ratio):
    """Phase traces of runs continued past t_end (any status), with their class at their last snapshot."""
    out = []
    for folder in folders:
        for rf in subruns(folder):
            full = phase_trace(rf)      # (a restart repeats the snapshot at the checkpoint time)
            tr = [row for k, row in enumerate(full) if k == 0 or row["t"] > full[k - 1]["t"]]
            ts = rf.timeseries
            out.append({"run": os.path.join(folder, os.path.basename(rf.path)), "status": rf.status,
                        "reason": rf.manifest.get("reason"), "f": float(rf.params["anchor_fraction"]),
                        "seed": int(rf.params["seed"]), "t_last": float(ts["t"].iloc[-1]),
                        "class_at_last_snapshot": classify_phase(tr, ratio)[0],
                        "trace": [{k: row[k] for k in ("t", "largest", "v_L", "E_L", "E_tot", "r", "v_A", "r_A")}
                                  for row in tr],
                        "Ekin": [(float(t), float(e)) for t, e in zip(ts["t"], ts["Ekin"])][::25],
                        "mobile": [(float(t), float(m)) for t, m in zip(ts["t"], ts["mobile"])][::25]})
    return out


def markdown_long(rows):
    L = ["## Runs continued past t_end (not counted above)", ""]
    for r in rows:
        L += [f"{r['run']} (f = {r['f']:g}, seed {r['seed']}): {r['status']}"
              + (f" ({r['reason']})" if r["reason"] else "") + f", last record t = {r['t_last']:.2f} s; class at its "
              f"last snapshot: {r['class_at_last_snapshot']}.", "",
              "| t (s) | largest (particles) | v_L (m/s) | r | v_A (m/s) | r_A | E_L (J) | E_tot (J) |",
              "|---|---|---|---|---|---|---|---|"]
        for q in r["trace"][1:]:
            L.append(f"| {q['t']:.2f} | {q['largest']} | {q['v_L']:.3g} | {q['r']:.4f} | {q['v_A']:.3g} | {q['r_A']:.4f} | "
                     f"{q['E_L']:.3g} | {q['E_tot']:.3g} |")
        L += ["", "Ekin (timeseries) and mobile mass fraction: "
              + ", ".join(f"t {t:.1f}: {e:.2g} J, {m:.2f}" for (t, e), (_, m) in zip(r["Ekin"], r["mobile"])), ""]
    return "\n".join(L)


def main(argv):
    pos, words = split_argv(argv)
    try:
        kw, _ = params.parse(PARAMS, words)
        if not pos:
            raise params.ParamError("SWEEP_DIR", "give at least one sweep folder")
        for d in pos:
            if not os.path.isdir(d):
                raise params.ParamError("SWEEP_DIR", f"no folder {d}")
        for d in (x for x in kw["long"].split(",") if x):
            if not os.path.isdir(d):
                raise params.ParamError("long", f"no folder {d}")
    except params.ParamError as e:
        params.fail(e)
    res, runs = study(pos, conf=kw["conf"], ratio=kw["ratio"], n_boot=kw["bootstrap"], ratio_alt=kw["ratio_alt"])
    longs = [d for d in kw["long"].split(",") if d]
    if longs:
        res["long_runs"] = long_runs(longs, kw["ratio"])
    os.makedirs(kw["figdir"], exist_ok=True)
    os.makedirs(os.path.dirname(kw["report"]) or ".", exist_ok=True)
    plot(res, runs, os.path.join(kw["figdir"], "surge_probability.png"))
    with open(kw["report"], "w") as fh:
        fh.write(markdown(res) + ("\n" + markdown_long(res["long_runs"]) if longs else ""))
    with open(os.path.splitext(kw["report"])[0] + ".json", "w") as fh:
        json.dump(res, fh, indent=1, default=float)


if __name__ == "__main__":
    main(sys.argv[1:])
