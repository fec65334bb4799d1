"""Viscous creep by melting/refreezing bonds: Glen's law, no flow without creep,
refreezing at the asked rate, steady creep, restart with the engine's random state."""
import math
import os

import numpy as np
import pandas as pd
import pytest

from analysis import glen_fit

A = 8e-20        # calibrated: A_raw = A/c = 2e-20 keeps the creep time >> the elastic response time
A_RAW = 2e-20
E = 1e9
DT = 2.4e-4      # about the default dt of these blocks


def glen_words(stress, dim, relax_times=3.0):
    lam = A_RAW * E * stress ** 2
    K = int(min(1000, max(1, 0.05 / (3 * lam * DT))))
    size = ["Lx=16", "Lz=16"] if dim == 2 else ["Lx=6", "Ly=6", "Lz=6"]
    return [f"dim={dim}", *size, f"stress={stress}", f"A={A}", f"t_end={relax_times / lam:.4g}",
            f"melt_period={K}"]


@pytest.mark.parametrize("dim", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_glen_law_fast(scene_runner, dim):
    runs = []
    for s in (1e5, 1.7e5, 3e5):
        r = scene_runner("glen_creep", *glen_words(s, dim), sub=f"s{s:g}")
        assert r.rc == 0, r.stderr
        if s < 3e5:     # quasi-static: no inertia warning (at 3e5 Pa the ratio is 9.5 and A -8 %: warned)
            assert "creep outruns" not in r.stderr
        runs.append(r.out)
    rows = glen_fit.load_runs(runs)
    f = glen_fit.fit(rows)
    assert abs(f["n"] - 3.0) < 0.3, f
    assert abs(f["A_n3"] / A - 1.0) < 0.2, f
    # the flow is isochoric (ice is incompressible): lateral rates balance the vertical one
    for d in runs:
        s = pd.read_json(os.path.join(d, "summary.json"), typ="series")
        rates = s["strain_rates"]
        lat = rates["eps_xx"]["rate_per_s"] + (rates["eps_yy"]["rate_per_s"] if dim == 3 else 0.0)
        assert lat == pytest.approx(-rates["eps_zz"]["rate_per_s"], rel=0.15)
        # the sample creeps without falling apart: melted bonds refreeze at once (relax mode);
        # at the largest stress a few bonds under the loaded top reach eps_c and fracture (2D,
        # 3e5 Pa: 2-3 of 797 in the second half, std 1.5 with a fixed K, 2.3 with the adaptive one)
        assert s["bonds_mean_second_half"] >= 0.99 * s["bonds_initial"]
        assert s["bonds_std_second_half"] <= 0.005 * s["bonds_initial"]
        ts = pd.read_csv(os.path.join(d, "timeseries.csv"))
        assert (ts["fragments"] <= 2).all()


def test_creep_is_steady(scene_runner):
    r = scene_runner("glen_creep", *glen_words(1.7e5, 2, relax_times=4.0))
    assert r.rc == 0, r.stderr
    ts = pd.read_csv(r.out + "/timeseries.csv")
    t, e = ts["t"].to_numpy(), ts["eps_zz"].to_numpy()
    T = t[-1]
    q3 = (t >= 0.5 * T) & (t < 0.75 * T)
    q4 = t >= 0.75 * T
    r3, r4 = np.polyfit(t[q3], e[q3], 1)[0], np.polyfit(t[q4], e[q4], 1)[0]
    assert r4 == pytest.approx(r3, rel=0.15)


def test_no_flow_without_creep(scene_runner):
    s = 1.7e5
    words = glen_words(s, 2) + ["melt=0", "refreeze_rate=0"]
    r = scene_runner("glen_creep", *words)
    assert r.rc == 0, r.stderr
    glen_rate = A * (s / 2) ** 3
    assert abs(r.summary["eps_e_rate_per_s"]) < 1e-3 * glen_rate, r.summary
    assert r.summary["melted"] == 0


def test_refreezing_rate(scene_runner):
    """A loose pile (bonds broken at start), melting off: unbonded contacts refreeze at lambda_f.

    Estimator: refreezing events / integral of the loose-contact count over time, which does not
    depend on contacts the settling pile makes or loses.  About 350 events: Poisson error 5 %."""
    lam_f = 5.0
    # creep_mode=raw: no creep constant is measured at this porosity (calibrated runs are refused), and none enters
    r = scene_runner("block", "Lx=24", "Lz=10", "porosity=0.999", "creep=1", "creep_mode=raw", "melt=0",
                     f"refreeze_rate={lam_f}", "melt_period=10", "t_end=0.5", "record_every=0.01")
    assert r.rc == 0, r.stderr
    ts = pd.read_csv(r.out + "/timeseries.csv")
    t, loose, frozen = ts["t"].to_numpy(), ts["loose"].to_numpy(), ts["refrozen"].to_numpy()
    w = np.nonzero((t > 0.02) & (t < 0.45))[0]
    i0, i1 = w[0], w[-1]
    events = frozen[i1] - frozen[i0]
    assert events > 200
    rate = events / np.trapz(loose[i0:i1 + 1], t[i0:i1 + 1])
    assert rate == pytest.approx(lam_f, rel=0.12)


def test_creep_restart_equals_uninterrupted(scene_runner):
    # creep_mode=raw: no creep constant is measured at porosity 0.05 (calibrated runs are refused)
    words = ["Lx=8", "Lz=8", "creep=1", "creep_mode=raw", "A=5e-18", "melt_period=5", "record_every=0.01",
             "porosity=0.05", "melt_mode=break", "refreeze_rate=20", "creep_read=yade"]   # (kinematic: tests/test_creep_kinematic.py)
    full = scene_runner("block", *words, "t_end=0.3", sub="full")
    half = scene_runner("block", *words, "t_end=0.15", sub="split")
    rest = scene_runner("block", *words, "t_end=0.3", "restart=1", sub="split")
    assert full.rc == 0 and half.rc == 0 and rest.rc == 0, rest.stderr
    assert full.manifest["info"]["creep"]["passes"] > 0
    assert rest.read("timeseries.csv") == full.read("timeseries.csv")


def test_bad_creep_mode_refused(scene_runner):
    r = scene_runner("block", "creep=1", "creep_mode=bogus")
    assert r.rc == 2 and "'creep_mode'" in r.stderr


# ------------------------------------------------------------------ no YADE
def test_glen_fit_recovers_synthetic_law():
    rng = np.random.default_rng(3)
    rows = []
    for tau in np.geomspace(1e4, 1e5, 6):
        rate = 2e-20 * tau ** 3 * math.exp(rng.normal(0, 0.03))
        rows.append({"tau": tau, "rate": rate, "err": 0.03 * rate})
    f = glen_fit.fit(rows)
    assert f["n"] == pytest.approx(3.0, abs=0.1)
    assert f["A_n3"] == pytest.approx(2e-20, rel=0.05)


def test_spreading_scene_maps_physical_time(scene_runner):
    """The Fig. 4 particle scene: snapshots at physical times t_sim A / A_phys."""
    r = scene_runner("spreading", "a=2", "t_end=3.2", "out_years=[0,0.01]", "melt_period=10")
    assert r.rc == 0, r.stderr
    stats = r.summary["outline_stats"]
    assert [round(s["t_phys_years"], 3) for s in stats[:2]] == [0.0, 0.01]
    # it spreads: the base widens and the block gets lower
    assert stats[-1]["base_width_m"] > stats[0]["base_width_m"]
    assert stats[-1]["height_m"] < stats[0]["height_m"]


# ------------------------------------------------------------------ the maths (engines/model/creep.py)
def test_melt_probability_from_the_papers_rate():
    """lambda = 2 A E^2 U / V with U the bond's elastic energy (paper Sect. 2).  A bond of normal
    force 1e4 N and shear force 2e3 N (kn = 1e8 N/m, ks = 4e7 N/m): U = 0.5 J + 0.05 J by hand;
    A = 2e-20 Pa^-3 s^-1, E = 1e9 Pa, V = 2 m^3 give lambda = 0.011 / s, so over 3 s it melts
    with probability 1 - exp(-0.033)."""
    from engines.model import creep
    U = creep.bond_energy([1e4 ** 2], [2e3 ** 2], [0.0], [0.0], 1e8, 4e7, 1.0, 1.0)
    assert U == pytest.approx([0.55], rel=1e-14)
    coef = creep.creep_coefficient(2e-20, 1e9, 2.0)
    assert coef == pytest.approx(0.02, rel=1e-14)
    lam = creep.melt_rates(U, coef)
    assert lam == pytest.approx([0.011], rel=1e-14)
    assert creep.melt_probability(lam, 3.0) == pytest.approx([1.0 - math.exp(-0.033)], rel=1e-14)
    # the rate is quadratic in the force (U ~ F^2): Glen's n = 3 once the force follows the stress
    assert creep.melt_rates(creep.bond_energy([2e4 ** 2], [0.0], [0.0], [0.0], 1e8, 4e7, 1.0, 1.0), coef) == \
        pytest.approx([4 * 0.01], rel=1e-14)
    # bending and twist count with their own stiffnesses; a spring of zero stiffness counts nothing
    assert creep.bond_energy([0.0], [9.0], [4.0], [1.0], 1.0, 0.0, 2.0, 0.5) == pytest.approx([2.0], rel=1e-14)
    assert creep.refreeze_probability(5.0, 0.1) == pytest.approx(1.0 - math.exp(-0.5), rel=1e-14)


def test_melt_draws_follow_the_probability():
    """10^5 bonds at p = 1 - exp(-0.1): the melted fraction within 4 sigma of p."""
    from engines.model import creep
    p = creep.melt_probability(np.full(100000, 0.05), 2.0)
    frac = (np.random.default_rng(7).random(len(p)) < p).mean()
    q = 1.0 - math.exp(-0.1)
    assert abs(frac - q) < 4 * math.sqrt(q * (1 - q) / len(p))


def test_relax_hand_computed_triangle():
    """Triangle 0-1-2 (a = 1), bond 01 stretched by 0.03, the others at rest, 01 melts.  Mean
    stretches: 0.015 at particles 0 and 1, 0 at 2, so Delta_01 = 0.03 - 0.015 = 0.015.  The
    trace 2 x 0.015 / 2 = 0.015 at particles 0 and 1 is then removed, half from each end:
    Delta = (0.0075, -0.00375, -0.00375), which sums to 0 (no volume change)."""
    from engines.model import creep
    ij = np.array([(0, 1), (1, 2), (0, 2)])
    unp = np.array([0.03, 0.0, 0.0])                 # pen = 0: stretch (unp - pen)/a
    pen = np.zeros(3)
    new = creep.relax_rest_overlaps(ij, np.array([0]), unp, pen, 1.0, 3, 2)
    assert np.allclose(new, [0.03 - 0.0075, 0.00375, 0.00375], rtol=0, atol=1e-15)
    assert (unp - new).sum() == pytest.approx(0.0, abs=1e-15)
    bare = creep.relax_rest_overlaps(ij, np.array([0]), unp, pen, 1.0, 3, 2, remove_trace=False)
    assert np.allclose(bare, [0.015, 0.0, 0.0], rtol=0, atol=1e-15)
    assert np.array_equal(creep.relax_rest_overlaps(ij, np.array([], int), unp, pen, 1.0, 3, 2), unp)


def test_exchange_breaks_only_long_separated_melted_bonds():
    """rest_ref = a = 1, break_stretch = 0.3: a melted bond resting at 1.35 whose spheres are apart
    breaks; resting at 1.35 but touching, or at 1.2, it does not."""
    from engines.model import creep
    unp = np.array([-0.35, -0.35, -0.2, -0.35])
    pen = np.array([-0.1, 0.0, -0.1, -0.1])
    gone = creep.exchange_mask(np.array([0, 1, 2]), unp, pen, 1.0, 1.0, 0.3)
    assert gone.tolist() == [True, False, False]     # bond 3 did not melt


def test_creep_faster_than_the_elastic_response_is_slowed_and_warned(scene_runner):
    """Ten times the Glen sweep's A at its largest stress: the creep time (0.04 s) is 3 times the
    block's elastic time L/c_p (0.015 s), so the block cannot follow its own creep.  Measured A is
    then about half the asked one, and the engine says so (engines/model/creep.py
    QUASI_STATIC_WARN)."""
    A10 = 10 * A
    r = scene_runner("glen_creep", "dim=2", "Lx=16", "Lz=16", "stress=3e5", f"A={A10}",
                     f"t_end={4 / (A_RAW * 10 * E * 9e10):.4g}", "melt_period=5", "melt_lambda_dt=0")
    assert r.rc == 0, r.stderr
    assert "creep outruns the block's elastic response" in r.stderr, r.stderr[-2000:]
    s = r.summary
    assert s["A_measured"] < 0.7 * A10, s["A_measured"] / A10        # measured 0.53
    ts = pd.read_csv(r.out + "/timeseries.csv")
    assert ts["creep_time_ratio"].iloc[-1] < 10
