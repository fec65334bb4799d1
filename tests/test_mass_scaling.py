"""Mass scaling (``mass_scale``) for quasi-static creep: heavier particles, a longer time step, the
same creep.

Without gravity the density enters only the inertia, so while the creep stays slow against the
block's elastic response, Glen's rate cannot depend on the particles' mass.  The references come
from outside the code: the rate of the unscaled run, the requested A, and Newton's law for the
time step (an oscillator's period grows as the square root of its mass).
"""
import json
import os

import pytest

A = 8e-20          # calibrated, as in the Glen sweep (data/glen_creep.table)
STRESS = 1.7e5     # Pa: the sweep's point at which the relaxation time is 93 elastic response times


def words(scale, K):
    return ["dim=2", "Lx=16", "Lz=16", f"stress={STRESS}", f"A={A}", "t_end=6.92", f"melt_period={K}",
            "melt_lambda_dt=0", f"mass_scale={scale}"]


def outcome(run):
    assert run.rc == 0, run.stderr[-2000:]
    with open(os.path.join(run.out, "summary.json")) as f:
        s = json.load(f)
    with open(os.path.join(run.out, "manifest.json")) as f:
        m = json.load(f)
    return s, m


def test_mass_scaled_block_creeps_at_the_unscaled_rate(scene_runner):
    """mass_scale = 4 (relaxation still 47 elastic response times) with K halved, so lambda K dt and
    the number of melt passes stay the same: the rate is the unscaled run's within their errors
    and A as asked; the time step doubles (period ~ sqrt(mass))."""
    s1, m1 = outcome(scene_runner("glen_creep", *words(1, 120), sub="unscaled"))
    s4, m4 = outcome(scene_runner("glen_creep", *words(4, 60), sub="scaled"))
    r1, e1 = s1["eps_e_rate_per_s"], s1["eps_e_rate_err"]
    r4, e4 = s4["eps_e_rate_per_s"], s4["eps_e_rate_err"]
    assert abs(r4 - r1) < 3.0 * (e1 ** 2 + e4 ** 2) ** 0.5, (r1, e1, r4, e4)
    assert s4["A_measured"] == pytest.approx(A, rel=0.15)
    dt1, dt4 = m1["info"]["dt_limit"], m4["info"]["dt_limit"]
    assert dt4 / dt1 == pytest.approx(2.0, rel=1e-6)
    assert abs(s4["creep_passes"] - s1["creep_passes"]) <= 1


@pytest.mark.parametrize("extra", [["g=9.81"], ["dashpot=1"]])
def test_mass_scaling_refused_where_the_mass_is_not_only_inertia(scene_runner, extra):
    """Under gravity the weight would scale too, and a dashpot would weaken against the inertia:
    one line naming mass_scale, exit 2, nothing complete."""
    r = scene_runner("glen_creep", "mass_scale=10", *extra)
    assert r.rc == 2, r.stderr
    lines = [ln for ln in r.stderr.strip().splitlines() if not ln.startswith("Using python")]
    assert len(lines) == 1 and "'mass_scale'" in lines[0], r.stderr
    man = os.path.join(r.out, "manifest.json")
    assert not os.path.exists(man) or json.load(open(man))["status"] != "complete"
