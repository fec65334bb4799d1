"""Bond breaking on impact in 2D, in YADE (tests/impact_blocks.py): a 10 x 10 m bonded block hits a
30 x 10 m one at rest, at a = 1 m, eps_c = 1e-4, shear strength 0.35 (the calving cells of
report/calving_contacts.md).

The reference is 1D wave theory: a body hitting an equal one at rest at v sends a compressive
pulse of strain v / (2 c) into it, which the far free face returns as tension of the same size,
so bonds must break above about v* = 2 c eps_c, c the 2D P-wave speed sqrt(E / (rho (1 - nu^2))),
whatever the stiffness of the contact through which the pulse enters (it only shapes the pulse's
front).  Measured (2023.02a): the first bonds break between 0.08 and 0.09 m/s with contacts as
stiff as the bonds, 0.08-0.10 at 0.3 of it and 0.10-0.12 at 0.1 (v* = 0.22 m/s; shear strength 1
moves the stiff contact's onset to 0.10-0.13 m/s); with local damping D = 0.13 0.16-0.22 m/s, with
D = 0.258 0.4-0.6 m/s (the moving block breaking from 0.3 m/s), with the dashpot C' = 1e5 0.09-0.2 m/s."""
import json
import math
import os
import subprocess

import pytest

from conftest import PY, ROOT

E, RHO, NU, EPS_C = 1e9, 917.0, 0.3, 1e-4
C = math.sqrt(E / (RHO * (1.0 - NU * NU)))     # 2D P-wave speed [m/s]
V_STAR = 2.0 * C * EPS_C                       # 0.22 m/s
V_FAST = 1.3                                   # the calving runs' peak rms speed (report/calving_contacts.md)
CASES = [(v, r) for r in (1.0, 0.1) for v in (0.25 * V_STAR, V_STAR, V_FAST)]
DAMPED = [("local", 0.4), ("dashpot", V_STAR)]   # D = 0.258 (calving's, from C' = 1e5) and the dashpot C' = 1e5


@pytest.fixture(scope="module")
def impacts():
    cases = ([{"v": v, "contact_stiffness": r, "eps_c": EPS_C} for v, r in CASES]
             + [{"v": 0.4, "local_damping": 0.258}, {"v": V_STAR, "dashpot": 1e5, "dashpot_mode": "full"}])
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "impact_blocks.py"), json.dumps(cases)],
                       capture_output=True, text=True, timeout=300, cwd=ROOT,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 0, p.stderr[-3000:]
    return dict(zip(CASES + DAMPED, json.loads(p.stdout.strip().splitlines()[-1])))


def test_blocks_are_bonded_and_apart(impacts):
    for r in impacts.values():
        assert r["bonds_bonded"] == sum(r["bonds"])          # every lattice bond, none across the gap
        assert r["c"] == pytest.approx(C, rel=1e-3)          # the lattice's nu is 0.3


def test_impact_breaks_bonds_above_the_wave_speed_whatever_the_contact(impacts):
    """Below v*/4 no bond breaks; at v* bonds break in the struck block with contacts as stiff as
    the bonds and with contacts ten times softer alike."""
    for r in (1.0, 0.1):
        assert impacts[(0.25 * V_STAR, r)]["broken"] == [0, 0], r
        assert impacts[(V_STAR, r)]["broken"][1] > 0.02 * impacts[(V_STAR, r)]["bonds"][1], r


def test_soft_contacts_leave_most_of_a_fast_impact(impacts):
    """At the calving runs' peak speed (six times v*) contacts ten times softer than the bonds
    still break more than half the struck block's bonds (and at least 70 % of what stiff
    contacts break)."""
    soft, stiff = impacts[(V_FAST, 0.1)]["broken"][1], impacts[(V_FAST, 1.0)]["broken"][1]
    n = impacts[(V_FAST, 0.1)]["bonds"][1]
    assert soft > 0.5 * n
    assert soft > 0.7 * stiff


def test_damping_in_the_frame_of_the_struck_block(impacts):
    """NewtonIntegrator's local damping acts on each particle's absolute motion, not on relative
    motion: at D = 0.258 a block hitting one at rest at 0.4 m/s loses bonds itself while the
    struck block keeps every bond.  The paper's C' as a dashpot on relative velocities (full mode,
    as HiDEM applies it) leaves the struck block breaking at v* as without damping."""
    loc = impacts[("local", 0.4)]["broken"]
    assert loc[0] > 0 and loc[1] == 0
    dp = impacts[("dashpot", V_STAR)]
    assert dp["broken"][1] > 0.02 * dp["bonds"][1]
