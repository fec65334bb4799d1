"""analysis/surge_probability.py on synthetic data with known answers: exact binomial intervals, the
logistic fit of P(surge | f) and its f50 interval, the power-law goodness-of-fit test, the phase measure."""
import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis import powerlaw_fit
from analysis import surge_probability as sp
from analysis.run_folder import RunFolder


# ------------------------------------------------------------------ Clopper-Pearson
def test_clopper_pearson_closed_forms():
    # k = 0: hi solves (1 - p)^n = 0.025; k = n: lo solves p^n = 0.025
    assert sp.clopper_pearson(0, 5) == pytest.approx((0.0, 1 - 0.025 ** (1 / 5)), abs=1e-12)
    assert sp.clopper_pearson(5, 5) == pytest.approx((0.025 ** (1 / 5), 1.0), abs=1e-12)
    # 1 of 10 at 95 %: the tabulated (0.0025, 0.4450)
    lo, hi = sp.clopper_pearson(1, 10)
    assert lo == pytest.approx(0.00253, abs=5e-5) and hi == pytest.approx(0.4450, abs=5e-4)
    # mirror symmetry k <-> n - k
    lo, hi = sp.clopper_pearson(2, 7, 0.9)
    assert sp.clopper_pearson(5, 7, 0.9) == pytest.approx((1 - hi, 1 - lo), abs=1e-12)


@pytest.mark.parametrize("n", [2, 5, 12])
def test_clopper_pearson_covers_at_least_the_level(n):
    """Exact coverage sum_k Binom(k; n, p) [p in CI(k)] is >= 95 % for every p (the interval is conservative)."""
    cis = [sp.clopper_pearson(k, n) for k in range(n + 1)]
    for p in np.linspace(0.01, 0.99, 99):
        cov = sum(stats.binom.pmf(k, n, p) for k, (lo, hi) in enumerate(cis) if lo <= p <= hi)
        assert cov >= 0.95 - 1e-9, (p, cov)


def test_clopper_pearson_rejects_bad_counts():
    with pytest.raises(ValueError):
        sp.clopper_pearson(3, 2)
    with pytest.raises(ValueError):
        sp.clopper_pearson(0, 0)


# ------------------------------------------------------------------ logistic fit
def _draw(f50, w, xs, per, rng):
    x = np.repeat(xs, per)
    p = 1 / (1 + np.exp((x - f50) / w))
    return x, (rng.random(x.size) < p).astype(int)


def test_logistic_recovers_known_f50_and_width():
    rng = np.random.default_rng(7)
    x, y = _draw(0.3, 0.05, np.linspace(0, 0.6, 13), 150, rng)
    fit = sp.fit_logistic(x, y, grid=301)
    assert not fit["separated"]
    assert fit["f50"] == pytest.approx(0.3, abs=0.01)
    assert fit["w"] == pytest.approx(0.05, rel=0.15)
    lo, hi = fit["ci"]
    assert lo < 0.3 < hi and hi - lo < 0.03


def test_logistic_interval_covers_the_truth_in_most_replicates():
    """24 replicates of 5 seeds at 6 fractions around f50 = 0.15: a 95 % interval misses the truth in
    about 1.2 of them; more than 5 misses has probability < 0.1 %."""
    rng = np.random.default_rng(11)
    miss = 0
    for _ in range(24):
        x, y = _draw(0.15, 0.04, np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.3]), 5, rng)
        if y.min() == y.max():
            continue
        lo, hi = sp.fit_logistic(x, y, grid=121)["ci"]
        miss += not ((lo is None or lo <= 0.15) and (hi is None or 0.15 <= hi))
    assert miss <= 5


def test_logistic_separated_classes_give_the_gap():
    x = np.array([0.0, 0.0, 0.1, 0.1, 0.2, 0.2])
    y = np.array([1, 1, 0, 0, 0, 0])
    fit = sp.fit_logistic(x, y, grid=201)
    assert fit["separated"] and fit["gap"] == (0.0, 0.1)
    lo, hi = fit["ci"]
    assert (lo is None or lo <= 0.0) and hi >= 0.1


def test_logistic_needs_both_outcomes():
    with pytest.raises(ValueError):
        sp.fit_logistic([0.0, 0.1, 0.2], [0, 0, 0])


# ------------------------------------------------------------------ power-law goodness of fit
def test_power_law_cdf_matches_direct_sum():
    tau, s_min = 2.3, 2
    s = np.arange(s_min, 200000, dtype=float)
    pmf = s ** -tau
    pmf /= pmf.sum() + (200000.0 ** (1 - tau)) / (tau - 1)      # (+ the tail beyond the sum, as an integral)
    assert sp.power_law_cdf([2, 3, 10, 100], tau, s_min) == pytest.approx(np.cumsum(pmf)[[0, 1, 8, 98]], rel=1e-5)


def test_gof_accepts_a_power_law_and_rejects_a_cutoff():
    good = powerlaw_fit.sample_eq2(2.3, np.inf, 600, s_min=2, rng=5)
    r = sp.bootstrap_gof(good, 2, n_boot=20, rng=2)
    assert r["tau"] == pytest.approx(2.3, abs=4 * r["tau_err"])
    assert r["p_value"] > 0.05
    bad = powerlaw_fit.sample_eq2(1.5, 8.0, 600, s_min=2, rng=5)      # Eq. 2 with a strong cutoff
    assert sp.bootstrap_gof(bad, 2, n_boot=20, rng=2)["p_value"] < 0.05


# ------------------------------------------------------------------ phase measure
G_PAR = 9.81 * np.sin(np.pi / 10)


def _trace(v_of_t, times=(0.0, 3.75, 7.5, 11.25, 15.0)):
    return [{"t": t, "r": (v_of_t(t) / (G_PAR * t)) if t > 0 else None} for t in times]


def test_classify_phase_free_slide_creep_and_late_release():
    assert sp.classify_phase(_trace(lambda t: 0.9 * G_PAR * t), 0.1) == ("surging", 3.75)
    assert sp.classify_phase(_trace(lambda t: 0.2), 0.1)[0] == "quiescent"
    late = sp.classify_phase(_trace(lambda t: 0.9 * G_PAR * max(t - 9.0, 0.0)), 0.1)
    assert late == ("switched", 11.25)
    ground = [dict(row, largest=n) for row, n in zip(_trace(lambda t: 0.9 * G_PAR * t), (1000, 990, 400, 60, 2))]
    assert sp.classify_phase(ground, 0.1) == ("disintegrated", 11.25)


def _write_run(path, blocks, tilt=np.pi / 10, anchor_top=10.0):
    """A run folder with two snapshots (t = 0 at rest, t = 10 s moving): ``blocks`` = [(n particles,
    bonded as a chain or not, vx)] of unit-mass particles 1 m apart along x from x = 0 (a = 1 m)."""
    snap = path / "snapshots"
    snap.mkdir(parents=True)
    (path / "manifest.json").write_text(json.dumps({"status": "complete", "parameters": {
        "g": {"value": 9.81}, "tilt": {"value": tilt}, "a": {"value": 1.0}, "anchor_top": {"value": anchor_top}}}))
    rows, bonds, i = [], [], 0
    for n, bonded, vx in blocks:
        for k in range(n):
            rows.append((i + k, i + k, 0, 0, 0.5, 1.0, vx))
            if bonded and k:
                bonds.append((i + k - 1, i + k))
        i += n
    for k, t in enumerate((0.0, 10.0)):
        pd.DataFrame([(a, b, c, d, e, m, v if t > 0 else 0.0, 0.0, 0.0) for a, b, c, d, e, m, v in rows],
                     columns=["id", "x", "y", "z", "radius", "mass", "vx", "vy", "vz"]).to_csv(
            snap / f"{k:04d}_particles.csv", index=False)
        pd.DataFrame(bonds, columns=["id1", "id2"]).to_csv(snap / f"{k:04d}_bonds.csv", index=False)
    pd.DataFrame({"index": [0, 1], "t": [0.0, 10.0], "step": [0, 1], "particles": ["0000_particles.csv",
                  "0001_particles.csv"], "bonds": ["0000_bonds.csv", "0001_bonds.csv"]}).to_csv(
        snap / "snapshots.csv", index=False)
    return RunFolder(path)


def test_phase_trace_follows_the_block_not_the_debris(tmp_path):
    """A 50-particle block creeping at 0.2 m/s and 20 loose particles at 30 m/s: the debris carries
    20 x 900 / 2 = 9000 J of the 9001 J, the block 50 x 0.04 / 2 = 1 J."""
    rf = _write_run(tmp_path / "run", [(50, True, 0.2), (20, False, 30.0)])
    tr = sp.phase_trace(rf)
    last = tr[-1]
    assert last["largest"] == 50 and last["v_L"] == pytest.approx(0.2)
    assert last["E_L"] == pytest.approx(1.0) and last["E_tot"] == pytest.approx(9001.0)
    assert last["r"] == pytest.approx(0.2 / (G_PAR * 10.0))
    assert tr[0]["r"] is None
    assert sp.classify_phase(tr, 0.1)[0] == "quiescent"
    # the first 10 m (particles x = 0..9) are all block
    assert last["v_A"] == pytest.approx(0.2)


def test_top_anchor_particles_are_followed_by_id(tmp_path):
    """anchor_top = 60 m: the 50 block particles and the first 10 loose ones, (50 x 0.2 + 10 x 30) / 60."""
    rf = _write_run(tmp_path / "run", [(50, True, 0.2), (20, False, 30.0)], anchor_top=60.0)
    assert sp.phase_trace(rf)[-1]["v_A"] == pytest.approx((50 * 0.2 + 10 * 30) / 60)
