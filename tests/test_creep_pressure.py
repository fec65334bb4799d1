"""Glen's law does not depend on pressure: a block in uniaxial compression creeps at the same rate
with a confining pressure p on its sides added to both stresses (the deviator unchanged).

The paper's melt rate (Sect. 2: lambda = 2 A U E^2 / a^2, U the bond's whole elastic energy,
``melt_energy=full``) counts the energy a pressure stores, so a confined block creeps faster; the
bond energy less its share of the local mean strain (``melt_energy=deviatoric``) keeps Glen's
pressure independence.  The reference numbers come from outside the code: equal rates (Glen's law),
and A as asked (the calibration was measured without confinement, in raw mode).
"""
import json
import os

import numpy as np
import pytest

from engines.model import creep as model

A = 8e-20          # calibrated; A_raw = A / c keeps the creep time >> the elastic response time
STRESS = 1.7e5     # Pa: the Glen sweep's point with the same A, K and duration (data/glen_creep.table)
CONFINING = 2 * STRESS  # p / tau_e = 4: the Weertman slab's bed has p / tau about 3


def words(energy, p, size=16):
    return ["dim=2", f"Lx={size}", f"Lz={size}", f"stress={STRESS}", f"confining={p}", f"A={A}", "t_end=6.92",
            "melt_period=120", "melt_lambda_dt=0", f"melt_energy={energy}"]


def rate_factor(run):
    assert run.rc == 0, run.stderr[-2000:]
    with open(os.path.join(run.out, "summary.json")) as f:
        s = json.load(f)
    return s["A_measured"], s["A_measured_err"]


def test_deviatoric_stretch_is_zero_under_a_uniform_stretch():
    """A patch stretched alike in every direction (a pressure) has no deviatoric stretch; a pure
    shear keeps its stretches (they sum to zero at every particle of a symmetric star)."""
    ij = np.array([[0, k] for k in range(1, 7)] + [[k, k % 6 + 1] for k in range(1, 7)])
    d = model.deviatoric_stretch(ij, np.full(len(ij), -3e-4), 7)
    assert np.abs(d).max() < 1e-18
    ang = np.arange(6) * np.pi / 3
    shear = 1e-4 * np.cos(2 * ang)              # e_xx = -e_zz: stretch e cos(2 phi) of spokes at phi
    s = np.concatenate([shear, np.zeros(6)])
    d = model.deviatoric_stretch(ij, s, 7)
    assert np.allclose(d[:6], shear - 0.5 * (0.0 + s[:6] / 3), atol=1e-18)


@pytest.mark.parametrize("size,tol", [(16, 0.35), pytest.param(32, 0.15, marks=pytest.mark.slow)])
def test_deviatoric_melt_energy_creeps_independently_of_pressure(scene_runner, size, tol):
    """Within a lattice surface effect that falls with a / L: the confined block creeps -25 % slower
    at 16 particles across and -10 % at 32 (measured; standard errors 2-6 %).  Its surface layers
    answer a pressure with a deviatoric strain of their own (pure pressure on the 16 m block: the
    horizontal and inclined bonds of the central third within 2 %, of the whole block 10 %), and in
    uniaxial compression the layers share the load in parallel."""
    a0, e0 = rate_factor(scene_runner("glen_creep", *words("deviatoric", 0.0, size), sub="free"))
    ap, ep = rate_factor(scene_runner("glen_creep", *words("deviatoric", CONFINING, size), sub="confined"))
    assert a0 == pytest.approx(A, rel=0.1)
    assert abs(ap / a0 - 1.0) < tol, (a0, ap, e0, ep)


def test_full_melt_energy_creeps_faster_under_pressure(scene_runner):
    """The paper's rule: the pressure's elastic energy melts bonds too (measured 6.8x at 9.5e4 Pa,
    p = 2e5 Pa)."""
    ap, _ = rate_factor(scene_runner("glen_creep", *words("full", CONFINING), sub="confined"))
    assert ap > 2.0 * A, ap          # (measured 4.93e-19 ± 1.3 %, 6.2 A)
