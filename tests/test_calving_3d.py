"""analysis/calving_3d.py and the powerlaw_fit pieces it uses: the fitted sample, the tau test and the
cost numbers, on synthetic data with known answers."""
import math

import numpy as np
import pytest

from analysis import calving_3d, powerlaw_fit


def test_fit_sample_drops_the_heaviest_piece_and_sizes_below_two():
    counts = np.array([1, 1, 5, 40, 3, 2, 1, 40])
    masses = np.array([1, 1, 5, 39, 3, 2, 1, 41.0])     # the last 40 is the heaviest
    got = powerlaw_fit.fit_sample(counts, masses)
    assert sorted(got.tolist()) == [2, 3, 5, 40]
    assert sorted(powerlaw_fit.fit_sample(counts).tolist()) == [2, 3, 5, 40]


def test_tau_test_keeps_the_true_exponent_of_3d_theory():
    """Sizes drawn from Eq. 2 with tau = 5/3, s0 = 30 (s >= 2): the free fit finds 5/3 within 4 standard
    errors and the test of tau = 5/3 does not reject it at the 0.1 % level."""
    s = powerlaw_fit.sample_eq2(5.0 / 3.0, 30.0, 4000, s_min=2, rng=7)
    t = powerlaw_fit.exponent_test(s, 5.0 / 3.0)
    assert abs(t["free"].tau - 5.0 / 3.0) < 4 * t["free"].tau_err
    assert t["lr"]["dof"] == 1
    assert t["lr"]["p_value"] > 1e-3


def test_tau_test_rejects_a_wrong_exponent():
    """Eq. 2 with tau = 1.5 drawn, tau = 5/3 tested: rejected."""
    s = powerlaw_fit.sample_eq2(1.5, 50.0, 4000, s_min=2, rng=3)
    assert powerlaw_fit.exponent_test(s, 5.0 / 3.0)["lr"]["p_value"] < 1e-4


def test_tau_test_on_a_pure_power_law_counts_the_boundary_fit_as_eq2():
    """A pure power law with tau = 2.5 (a draw whose free fit has its optimum at s0 = inf): the test
    still has 1 dof, its statistic is 2 (lnL_free - lnL_fixed) and tau = 5/3 is rejected."""
    s = powerlaw_fit.sample_eq2(2.5, math.inf, 3000, s_min=2, rng=2)
    t = powerlaw_fit.exponent_test(s, 5.0 / 3.0)
    assert t["free"].model == "power_law"
    assert abs(t["free"].tau - 2.5) < 4 * t["free"].tau_err
    assert t["lr"]["dof"] == 1
    assert t["lr"]["statistic"] == pytest.approx(2 * (t["free"].loglik - t["fixed"].loglik))
    assert t["lr"]["p_value"] < 1e-6


def test_cost_numbers():
    man = {"info": {"particles": 1000, "bonds_initial": 5000}, "steps": 20000, "t_sim": 4.0, "wall_s": 400.0,
           "dt": 2e-4}
    c = calving_3d.cost(man)
    assert c["wall_per_sim_s"] == pytest.approx(100.0)
    assert c["steps_per_s"] == pytest.approx(50.0)
    assert c["particle_steps_per_s"] == pytest.approx(5.0e4)


def test_eq2_pmf_sums_to_one_and_has_the_power_law_slope():
    s = np.arange(2, 10 ** 6 + 1)
    p = calving_3d.eq2_pmf(s, 5.0 / 3.0, 1e4)
    assert p.sum() == pytest.approx(1.0)
    assert np.log(p[198] / p[98]) / np.log(200 / 100) == pytest.approx(-5.0 / 3.0 - (100 / 1e4) / np.log(2), rel=1e-9)


def test_as_eq2_counts_the_cutoff_of_a_boundary_fit():
    s = powerlaw_fit.sample_eq2(2.5, math.inf, 3000, s_min=2, rng=2)
    pl = powerlaw_fit.fit_power_law(s, s_min=2)
    assert pl.n_params == 1 and powerlaw_fit.as_eq2(pl).n_params == 2
    assert powerlaw_fit.as_eq2(pl).loglik == pl.loglik


def test_cost_of_a_restarted_run_has_no_rates():
    man = {"info": {"particles": 1000, "bonds_initial": 5000}, "steps": 20000, "t_sim": 4.0, "wall_s": 100.0,
           "parameters": {"restart": {"value": True}}}
    c = calving_3d.cost(man)
    assert c["restarted"] and math.isnan(c["wall_per_sim_s"]) and math.isnan(c["particle_steps_per_s"])
