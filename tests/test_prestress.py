"""Cryostatic prestress (prestress=cryostatic) and Weibull bond strengths.

Reference: a lattice at the isotropic stress -p(z) with p = rho g depth (less the
water pressure under water, since buoyancy is a body force here) is in static
equilibrium away from its free faces -- the divergence of the stress balances
the weight.  So at t = 0+ interior particles do not accelerate, while in a
stress-free lattice they fall freely (g t) until the floor's compression wave
reaches them; free faces are unbalanced and move outwards.
"""
import math
import os

import numpy as np
import pandas as pd
import pytest

G = 9.81
DT, STEPS = 1e-4, 10


def _last(res):
    idx = pd.read_csv(f"{res.out}/snapshots/snapshots.csv")
    return pd.read_csv(f"{res.out}/snapshots/{idx['particles'].iloc[-1]}")


def _interior(p, a, dim):
    m = ((p.x > p.x.min() + 2 * a) & (p.x < p.x.max() - 2 * a) & (p.z > p.z.min() + 4 * a)
         & (p.z < p.z.max() - 2 * a))
    if dim == 3:
        m &= (p.y > p.y.min() + 2 * a) & (p.y < p.y.max() - 2 * a)
    return p[m]


@pytest.mark.parametrize("dim,water", [(2, False), (2, True), (3, False)])
def test_cryostatic_interior_starts_in_equilibrium(scene_runner, dim, water):
    size = ["Lx=12", "Lz=12"] + (["Ly=8"] if dim == 3 else [])
    words = [f"dim={dim}", *size, "floor=rigid", f"dt={DT}", f"t_end={DT * STEPS}", "local_damping=0",
             "record_every=0.001"] + (["water=1", "water_level=8", "water_period=1"] if water else [])
    vz = {}
    for ps in ("none", "cryostatic"):
        r = scene_runner("block", *words, f"prestress={ps}", sub=ps)
        assert r.rc == 0, r.stderr[-2000:]
        p = _last(r)
        inner = _interior(p, 1.0, dim)
        assert len(inner) > 5
        vz[ps] = float(inner.vz.abs().mean())
        if ps == "cryostatic":
            right = p[p.x > p.x.max() - 0.1]
            assert right.vx.mean() > 0, "the free face must move outwards"
            assert r.manifest["info"]["prestress_bond_force_max_N"] > 0
    t = DT * STEPS
    # stress-free interior: free fall (or buoyant rise, 0.12 g) until the wave comes
    assert vz["none"] > 0.1 * G * t
    assert vz["cryostatic"] < 0.02 * G * t


@pytest.mark.parametrize("m", [2.0, 3.0, 8.0])
def test_weibull_strength_factors_match_the_distribution(m):
    from engines.model.ice import weibull_factors
    w = weibull_factors(200000, m, seed=3)
    cv = math.sqrt(math.gamma(1 + 2 / m) / math.gamma(1 + 1 / m) ** 2 - 1)   # Weibull moments
    assert abs(w.mean() - 1) < 0.01
    assert abs(w.std() / w.mean() - cv) < 0.02 * cv
    assert np.array_equal(w, weibull_factors(200000, m, seed=3))


def test_weibull_block_runs_and_is_seeded(scene_runner):
    a = scene_runner("block", "strength_weibull=3", "t_end=0.05", "eps_c=1e-5", "local_damping=0", sub="a")
    b = scene_runner("block", "strength_weibull=3", "t_end=0.05", "eps_c=1e-5", "local_damping=0", sub="b")
    assert a.rc == 0 and b.rc == 0, a.stderr[-2000:]
    assert a.read("timeseries.csv") == b.read("timeseries.csv")


@pytest.mark.parametrize("m", [3.0, 8.0])
def test_weibull_strengths_are_in_yade(scene_runner, m):
    """The bonds' strengths as YADE holds them (read from the run's checkpoint by
    tests/bond_strengths.py, about 5300 bonds of a 40 m block after 5 steps) follow the
    Weibull law of modulus m with the mean breaking force kn eps_c a: coefficient of
    variation sqrt(Gamma(1+2/m)/Gamma(1+1/m)^2 - 1) (0.363 at m = 3, 0.148 at m = 8; the
    sampling error at N = 5300 is 1-1.4 % of it), the shape by a Kolmogorov-Smirnov test
    against F(x) = 1 - exp(-(x/lambda)^m), lambda = mean/Gamma(1+1/m), and every bond's
    shear strength at shear_strength_ratio times its normal one.  Measured: CV 0.3634 at
    m = 3 (analytic 0.3634), 0.1484 at m = 8 (0.1484); mean 1.0005 and 1.0002 kn eps_c a;
    KS p-values 0.997."""
    import json
    import subprocess

    from scipy import stats

    from conftest import PY, ROOT
    eps_c, ratio = 3e-4, 0.35
    r = scene_runner("block", "Lx=40", "Lz=40", f"strength_weibull={m}", f"eps_c={eps_c}",
                     f"shear_strength_ratio={ratio}", "t_end=1e-3")
    assert r.rc == 0, r.stderr[-2000:]
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "bond_strengths.py"), r.out], capture_output=True,
                       text=True, timeout=300, cwd=ROOT, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 0, p.stderr[-2000:]
    d = json.loads(p.stdout.strip().splitlines()[-1])
    fn, fs, kn = np.array(d["normal"]), np.array(d["shear"]), np.array(d["kn"])
    n = len(fn)
    assert n > 5000 and n == r.manifest["info"]["bonds_initial"]          # none broke yet
    cv = math.sqrt(math.gamma(1 + 2 / m) / math.gamma(1 + 1 / m) ** 2 - 1)
    f_mean = kn * eps_c * 1.0                                               # a = 1 m
    assert fn.mean() == pytest.approx(f_mean.mean(), rel=5 * cv / math.sqrt(n))
    assert fn.std() / fn.mean() == pytest.approx(cv, rel=0.05)
    lam = fn.mean() / math.gamma(1 + 1 / m)
    assert stats.kstest(fn, lambda x: 1 - np.exp(-(x / lam) ** m)).pvalue > 1e-3
    np.testing.assert_allclose(fs / fn, ratio, rtol=1e-12)


def test_prestress_refuses_tilt(scene_runner):
    r = scene_runner("block", "prestress=cryostatic", "tilt=0.1", "t_end=0.01")
    assert r.rc == 2 and "prestress" in r.stderr
