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
SOFT = (0.1, 0.3)       # contact_stiffness (engines/yade/contacts.py) of the soft-contact cases
FLOOR = {"floor_kn": 1e8, "floor_ks": 1e7}    # calving's mud floor (floor_kn, floor_ks defaults)
BARS = [(n, r) for n in (10, 1) for r in (1.0, SOFT[0])]   # (short bar's particles, contact_stiffness)
SCENE_DT = 0.24         # the scenes' dt / sqrt(m/kn) (calving, a = 1 m: dt 2.49e-4 s, sqrt(m/kn) 1.02e-3 s)


@pytest.fixture(scope="module")
def pair():
    import json
    import subprocess
    from conftest import PY, ROOT
    cases = ([{"mode": "collide", "C": c, "a": a} for c, a in COLLISIONS]
             + [{"mode": "collide", "C": 1e5, "a": 1.0, "dt_frac": SCENE_DT}]
             + [{"mode": "pull", "a": a, "eps_c": e} for a, e in PULLS]
             + [{"mode": "collide", "C": 0.0, "a": 1.0, "contact_stiffness": r} for r in SOFT]
             + [{"mode": "pull", "a": 1.0, "eps_c": 3e-4, "contact_stiffness": SOFT[0]}]
             + [{"mode": "drop", "a": 1.0, "contact_stiffness": r, **FLOOR} for r in (1.0,) + SOFT]
             + [{"mode": "bars", "n_short": n, "n_long": 40, "contact_stiffness": r, "traversals": 2}
                for n, r in BARS])
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "collision_pair.py"), json.dumps(cases)],
                       capture_output=True, text=True, timeout=300, cwd=ROOT,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads(p.stdout.strip().splitlines()[-1])
    k = len(COLLISIONS) + 1 + len(PULLS)
    ns = len(SOFT)
    return {"collide": res[:len(COLLISIONS)], "scene_dt": res[len(COLLISIONS)], "pull": res[len(COLLISIONS) + 1:k],
            "soft": res[k:k + ns], "soft_pull": res[k + ns], "drop": res[k + ns + 1:k + 2 * ns + 2],
            "bars": dict(zip(BARS, res[k + 2 * ns + 2:]))}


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


def test_soft_contacts_ring_at_their_own_stiffness(pair):
    """With contact_stiffness r, two unbonded particles meeting head-on stay in contact for half
    the period of a spring r kn between them (pi sqrt(m/2 / (r kn)), the harmonic oscillator with
    the reduced mass) and rebound elastically (no damping); at r = 1 that is the bonds' kn."""
    for r, c in zip(SOFT, pair["soft"]):
        assert c["touched"] and not c["bonded"]
        t_half = math.pi * math.sqrt(c["mass"] / 2 / (r * c["kn_map"]))
        # the contact is counted in whole steps: within two steps of the half period
        assert abs(c["contact_time"] - t_half) < 2 * c["dt"], (r, c["contact_time"], t_half)
        assert c["restitution"] == pytest.approx(1.0, abs=1e-3)
    # against each other: the contact lasts 1/sqrt(r) as long (the steps are the same)
    t1, t3 = (c["contact_time"] for c in pair["soft"])
    assert t1 / t3 == pytest.approx(math.sqrt(SOFT[1] / SOFT[0]), rel=0.01)


def test_soft_contacts_leave_bonds_and_floor_alone(pair):
    """Softening the contacts after bonding keeps the bond's force-stretch slope and strength, and
    a new ice-floor contact keeps the soft floor's springs (floor_kn, floor_ks)."""
    p = pair["soft_pull"]
    assert p["broke"] and p["kn_measured"] == pytest.approx(p["kn_map"], rel=1e-9)
    assert p["force_at_break"] == pytest.approx(p["kn_map"] * 3e-4 * 1.0, rel=2e-4)
    for d in pair["drop"]:
        assert d["kn_yade"] == pytest.approx(FLOOR["floor_kn"], rel=1e-9)
        assert d["ks_yade"] == pytest.approx(FLOOR["floor_ks"], rel=1e-9)


def test_soft_contacts_do_not_soften_a_long_pieces_impact(pair):
    """A bonded bar hitting a longer one at rest at v puts a compressive pulse of strain v / (2 c1)
    into it (two equal impedances, 1D wave theory; c1 = 2R sqrt(kn/m) the chain's sound speed),
    which the far free end reflects as tension of the same size.  A contact softer than the bonds
    only smooths the pulse's front: for a 10-particle bar at r = 0.1 the long bar's peak tension
    is the wave value (the stiff contact's discrete front overshoots it, by 1.5 measured); only a
    single particle's impact is softened.  So bonds break on impact above v = 2 c1 eps_c (0.2 m/s
    at eps_c = 1e-4) for any r, as soon as the piece is several particles long."""
    b = pair["bars"]
    for key, c in b.items():
        assert c["bonds_in_long"] == c["n_long"] - 1 and not c["bonded_across"], key
    wave = {key: c["v"] / (2 * c["c1"]) for key, c in b.items()}
    soft10, stiff10 = b[(10, SOFT[0])], b[(10, 1.0)]
    assert soft10["peak_tension"] == pytest.approx(wave[(10, SOFT[0])], rel=0.02)
    assert 1.0 < stiff10["peak_tension"] / wave[(10, 1.0)] < 1.7
    # one particle: the soft contact lowers the peak well below the wave value, the stiff one does not
    assert b[(1, SOFT[0])]["peak_tension"] < 0.7 * wave[(1, SOFT[0])]
    assert b[(1, 1.0)]["peak_tension"] == pytest.approx(wave[(1, 1.0)], rel=0.1)


def test_no_contact_damping_means_no_local_damping():
    assert material.local_damping_from_contact_damping(0.0, 8e8, 800.0) == 0.0
