"""analysis/finite_strain.py against an exact finite-strain Glen solution.

Incompressible 2D uniaxial compression under a constant top force F: the true stress is
sigma0 / (1 + eps_xx) = sigma0 exp(-e) with e = ln(1 + eps_xx) = -ln(1 + eps_zz), and Glen's law
de/dt = A (sigma/2)^3 integrates to e(t) = ln(1 + 3 k t) / 3, k = A (sigma0/2)^3.  The analysis
must recover A in every strain window, see J = 1, and keep a stopped run's windows."""
import json
import math

import numpy as np
import pytest

from analysis import finite_strain

SIGMA0, A = 3e6, 8e-22


def fake_run(path, status="complete", A_run=A, t_end=80.0, **settings):
    path.mkdir()
    k = A_run * (SIGMA0 / 2) ** 3
    t = np.linspace(0.0, t_end, 400)
    e = np.log1p(3 * k * t) / 3
    exx, ezz = np.expm1(e), np.expm1(-e)
    with open(path / "timeseries.csv", "w") as f:
        f.write("t,eps_xx,eps_zz\n")
        for row in zip(t, exx, ezz):
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    pars = {"stress": SIGMA0, "A": A, "dim": 2, "relax_volume": "linear", "relax_flip": 0.0,
            "local_damping": -1.0, "damp_gravity": False, "refreeze_rate": 0.01, **settings}
    man = {"scene": "glen_creep", "status": status, "reason": "particles left the domain" if status == "failed"
           else None, "parameters": {n: {"value": v, "unit": "-"} for n, v in pars.items()}}
    (path / "manifest.json").write_text(json.dumps(man))
    return str(path)


def test_recovers_glen_A_at_finite_strain(tmp_path):
    runs = finite_strain.load([fake_run(tmp_path / "linear")], [0.002, 0.02, 0.05, 0.1, 0.15, 0.2])
    ws = runs["linear"][1]
    assert len(ws) == 5
    for w in ws:
        assert w["rel"] == pytest.approx(0.0, abs=0.01), w
        assert w["J"] == pytest.approx(1.0, abs=1e-12)


def test_a_twice_faster_run_shows_plus_100_percent_and_a_stopped_run_is_kept(tmp_path):
    d = fake_run(tmp_path / "fast", status="failed", A_run=2 * A)
    runs = finite_strain.load([d], [0.002, 0.05, 0.1])
    (run, ws), = runs.values()
    assert run.status == "failed"
    assert [round(w["rel"], 2) for w in ws] == [1.0, 1.0]
    text = finite_strain.report(runs)
    assert "stopped: particles left the domain" in text
    assert math.isfinite(ws[0]["rel_err"])


def test_each_scheme_is_compared_with_the_linear_scheme_of_its_own_melt_energy(tmp_path):
    # full energy: linear at A, flips at 1.1 A; deviatoric: linear at 0.8 A, flips at 0.8 A
    dirs = [fake_run(tmp_path / "lin", A_run=A), fake_run(tmp_path / "flip", A_run=1.1 * A, relax_flip=0.05),
            fake_run(tmp_path / "dlin", A_run=0.8 * A, melt_energy="deviatoric"),
            fake_run(tmp_path / "dflip", A_run=0.8 * A, melt_energy="deviatoric", relax_flip=0.05)]
    runs = finite_strain.load(dirs, [0.002, 0.05])
    assert sorted(runs) == ["deviatoric linear", "deviatoric linear_flip", "linear", "linear_flip"]
    rows = {ln.split("|")[1].strip(): ln.split("|")[4].strip() for ln in finite_strain.report(runs).splitlines()[2:]}
    assert rows["linear_flip"].startswith("+10.0 ±")
    assert rows["deviatoric linear_flip"].startswith("+0.0 ±")      # against deviatoric linear, not linear (-20 %)
    assert rows["linear"] == rows["deviatoric linear"] == "–"
