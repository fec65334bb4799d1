"""The adaptive melt-pass period (``melt_lambda_dt``): the bias it controls and the period it picks.

A pass every Dt melts a bond at most once, with probability 1 - exp(-lambda Dt); the continuous
process would melt it lambda Dt times on average.  For lambda Dt << 1 the relative shortfall over
all bonds is sum(lambda^2) Dt / (2 sum(lambda)) (Taylor: 1 - exp(-x) = x - x^2/2 + O(x^3)), which
is what ``melt_weighted_rate`` times Dt/2 must give."""
import numpy as np
import pytest

from engines.model import creep


@pytest.mark.parametrize("sigma", [0.5, 1.5])
def test_undercount_is_half_the_melt_weighted_rate_times_dt(sigma):
    rng = np.random.default_rng(3)
    lam = rng.lognormal(0.0, sigma, 5000)         # bond melt rates [1/s], broad like a stressed block's
    lam_w = creep.melt_weighted_rate(lam)
    for theta in (0.01, 0.05):
        Dt = theta / lam_w
        exact = 1.0 - (1.0 - np.exp(-lam * Dt)).sum() / (lam * Dt).sum()   # events a pass misses
        assert exact == pytest.approx(theta / 2, rel=0.15 if sigma > 1 else 0.05)


def test_melt_weighted_rate_ignores_a_few_extreme_bonds():
    lam = np.full(1000, 1.0)
    lam[:3] = 50.0                                  # three bonds near failure
    assert creep.melt_weighted_rate(lam) < 0.25 * lam.max()
    assert creep.melt_weighted_rate(np.zeros(5)) == 0.0


def test_next_period_meets_the_target_within_its_bounds():
    dt = 2.4e-4
    for lam_w in (1e-3, 0.1, 1.0, 30.0, 1e4):
        K = creep.next_period(1000, 1000, lam_w, dt, 0.05)
        assert 1 <= K <= 1000
        if 1 < K < 1000:
            assert lam_w * K * dt <= 0.05 < lam_w * (K + 1) * dt
    assert creep.next_period(4, 1000, 0.0, dt, 0.05) == 8            # quiet: doubles
    assert creep.next_period(600, 1000, 0.0, dt, 0.05) == 1000       # up to the cap
    assert creep.next_period(50, 1000, 1e6, dt, 0.05) == 1           # never below one step
