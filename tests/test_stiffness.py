"""The linearised lattice mechanics (no YADE): analytic cases and calibration; and the micro
parameters in YADE, measured on two particles (tests/collision_pair.py): collision restitution
against the spring-dashpot one for C', bond fracture at eps_c."""
import math
import os

import numpy as np
import pytest

from engines.model import lattice, material, stiffness


def test_two_mass_spring_frequency():
    """Two free masses on one spring: omega^2 = 2k/m, so dt_crit = sqrt(2 m / k)."""
    pos = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    bonds = np.array([[0, 1]])
    k, m = 3.0e8, 500.0
    K = stiffness.assemble_stiffness(pos, bonds, k, 0.0, 0.0, 0.0, 0.5, dim=3)
    mvec = stiffness.mass_vector([m, m], [1.0, 1.0], 3)
    assert stiffness.critical_timestep(K, mvec) == pytest.approx(math.sqrt(2 * m / k), rel=1e-9)


def test_rigid_rotation_costs_no_energy():
    p = lattice.build_packing((4, 1, 4), 1.0, 2)
    K = stiffness.assemble_stiffness(p.pos, p.bonds, 1.0, 0.2, 0.1, 0.1, 0.5, dim=2)
    th = 1e-3
    c = p.pos.mean(0)
    u = np.zeros((p.n, 3))
    # small rigid rotation by th about y (right-handed: it takes z into x), particles rotating with it
    u[:, 0] = th * (p.pos[:, 2] - c[2])
    u[:, 1] = -th * (p.pos[:, 0] - c[0])
    u[:, 2] = th
    e = u.ravel() @ (K @ u.ravel())
    assert e < 1e-18
    # the same translation field without the particle rotation does cost energy (shear at contacts)
    u[:, 2] = 0.0
    assert u.ravel() @ (K @ u.ravel()) > 1e-9


def test_2d_static_solve_matches_closed_form():
    r = stiffness.shear_ratio_for_poisson_2d(0.3)
    C, nu = stiffness.modulus_factor_2d(r)
    assert nu == pytest.approx(0.3)
    p = lattice.build_packing((40, 1, 20), 1.0, 2)
    res = stiffness.static_tension(p, 1.0, r, 2 * r * 0.25, 2 * r * 0.25, 0.5)
    assert res["E"] == pytest.approx(C, rel=0.005)
    assert res["nu_xz"] == pytest.approx(0.3, abs=0.005)


def test_3d_calibration_file_is_current():
    """data/calibration.json agrees with a fresh static solve (smaller block: finite-size
    convergence is below 1 % between 8 and 16 m)."""
    C, _ = material.modulus_factor(3, 1.0 / 13.0, 2.0)
    C8, _ = material.measure_modulus_factor_3d(1.0 / 13.0, 2.0, size=8)
    assert C8 == pytest.approx(C, rel=0.01)


# ---------------------------------------------------------------- two particles in YADE
# tests/collision_pair.py builds two spheres with the block's material (material.micro_params)
# and its local damping (material.local_damping_from_contact_damping), E = 1e9 Pa, rho = 917.
# Measured on YADE 2023.02a at dt = 0.02 sqrt(m/kn): restitution within 4.3e-5 (relative) of
# the spring-dashpot value for C' = 3e4, 1e5, 3e5 N s/m (a = 1 m) and 1e5 (a = 2.5 m);
# +0.45 % at the scenes' dt (0.24 sqrt(m/kn)), -0.4 % to +1.4 % for 0.2-0.3 sqrt(m/kn) (the
# contact's few steps); bonds break within one step (1e-4 eps_c) of the stretch eps_c a.
COLLISIONS = [(3e4, 1.0), (1e5, 1.0), (3e5, 1.0), (1e5, 2.5)]
PULLS = [(1.0, 3e-4), (2.5, 1e-4)]
SCENE_DT = 0.24         # the scenes' dt / sqrt(m/kn) (calving, a = 1 m: dt 2.49e-4 s, sqrt(m/kn) 1.02e-3 s)


@pytest.fixture(scope="module")
def pair():
    import json
    import subprocess
    from conftest import PY, ROOT
    cases = ([{"mode": "collide", "C": c, "a": a} for c, a in COLLISIONS]
             + [{"mode": "collide", "C": 1e5, "a": 1.0, "dt_frac": SCENE_DT}]
             + [{"mode": "pull", "a": a, "eps_c": e} for a, e in PULLS])
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "collision_pair.py"), json.dumps(cases)],
                       capture_output=True, text=True, timeout=300, cwd=ROOT,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads(p.stdout.strip().splitlines()[-1])
    return {"collide": res[:len(COLLISIONS)], "scene_dt": res[len(COLLISIONS)], "pull": res[len(COLLISIONS) + 1:]}


def spring_dashpot_restitution(c, k, m_eff):
    """Linear spring-dashpot collision (textbook): e = exp(-pi zeta / sqrt(1 - zeta^2)),
    zeta = c / (2 sqrt(k m_eff)), contact ending when the overlap returns to zero."""
    zeta = c / (2.0 * math.sqrt(k * m_eff))
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def test_collision_restitution_is_the_dashpots(pair):
    """Two unbonded particles colliding head-on in YADE, damped only by the local damping the
    map derives from C', rebound with the restitution of a dashpot C' on a contact of
    stiffness kn between the two masses (reduced mass m/2); momentum is conserved."""
    for (c, a), r in zip(COLLISIONS, pair["collide"]):
        assert r["touched"] and not r["bonded"] and r["local_damping"] > 0
        # YADE's contact stiffness between two unbonded spheres and the body mass
        assert r["kn_yade"] == pytest.approx(r["kn_map"], rel=1e-12)
        assert r["mass"] == pytest.approx(917.0 * math.sqrt(3) / 2 * a ** 3, rel=1e-12)  # the ice of one cell
        e = spring_dashpot_restitution(c, r["kn_yade"], r["mass"] / 2)
        assert r["restitution"] == pytest.approx(e, rel=5e-4), (c, a, r["restitution"], e)
        assert abs(r["momentum_out"]) < 1e-9 * r["mass"]
    # the map does something: restitution falls with C' (0.92, 0.76, 0.43 at a = 1 m)
    es = [r["restitution"] for r in pair["collide"][:3]]
    assert es[0] > es[1] + 0.1 > es[2] + 0.2


def test_collision_restitution_at_the_scenes_time_step(pair):
    """At the time step a scene uses, a collision lasts about 9 steps and the measured
    restitution is 0.45 % above the dashpot's (C' = 1e5, a = 1 m); the map holds to that
    integration error (2 %: the spread measured for dt 0.2-0.3 sqrt(m/kn))."""
    r = pair["scene_dt"]
    e = spring_dashpot_restitution(r["C"], r["kn_yade"], r["mass"] / 2)
    assert r["restitution"] == pytest.approx(e, rel=0.02), (r["restitution"], e)


def test_bonded_pair_breaks_at_eps_c(pair):
    """A bonded pair pulled quasi-statically apart in YADE breaks when its stretch reaches
    eps_c a, at the force kn eps_c a, kn the force-stretch slope measured on the pair."""
    for (a, eps_c), r in zip(PULLS, pair["pull"]):
        assert r["broke"]
        # break between the last intact step and the first broken one (1e-4 eps_c a apart)
        assert r["stretch_at_break"] / a < eps_c * (1 + 1e-9)
        assert r["stretch_first_broken"] / a > eps_c * (1 - 1e-9)
        assert r["stretch_first_broken"] - r["stretch_at_break"] < 1.5e-4 * eps_c * a
        assert r["kn_measured"] == pytest.approx(r["kn_map"], rel=1e-9)
        assert r["force_at_break"] == pytest.approx(r["kn_measured"] * eps_c * a, rel=2e-4)


def test_no_contact_damping_means_no_local_damping():
    assert material.local_damping_from_contact_damping(0.0, 8e8, 800.0) == 0.0
