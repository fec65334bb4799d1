"""The wide-slab check (analysis/weertman_slab.py): its rate against the hand value of the FEM tests,
and its particle-rate estimator on displacements with a known answer."""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import weertman_slab as ws  # noqa: E402
from engines.model.constants import SECONDS_PER_YEAR  # noqa: E402


def test_rate_is_the_hand_value():
    # tests/test_stokes_spreading.py: the 30 m slab of real ice (rho 917, A 2.4e-24) sinks at 0.6978069 m/yr
    e = ws.weertman_rate(2.4e-24, 917.0, 9.81, 30.0)
    assert e * 30.0 * SECONDS_PER_YEAR == pytest.approx(0.6978069, rel=1e-6)


def test_central_rate_recovers_a_uniform_stretch():
    rng = np.random.default_rng(3)
    x0 = rng.uniform(-75, 75, 200) + 150.0
    e, dt = 7e-5, 30.0
    x1 = 150.0 + (x0 - 150.0) * math.exp(e * dt) + 0.4   # uniform true stretch plus a rigid shift
    rate, se = ws.central_rate(x0, x1, dt)
    assert rate == pytest.approx(e, rel=1e-9) and se < 1e-12
    noisy = x1 + rng.normal(0, 1e-3, x1.size)
    rate, se = ws.central_rate(x0, noisy, dt)
    assert abs(rate - e) < 4 * se and se > 0
