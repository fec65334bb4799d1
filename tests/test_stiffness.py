"""The linearised lattice mechanics (no YADE): analytic cases and calibration."""
import math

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


def test_micro_params_map_fracture_and_density():
    mp = material.micro_params(1e9, 917.0, 1.0, 3e-4, 2, 1 / 13, 2.0, 1.0)
    # YADE: kn = young * R and adhesion = normalCohesion * R^2
    assert mp.young * mp.radius == pytest.approx(mp.kn)
    assert mp.normal_cohesion * mp.radius ** 2 == pytest.approx(mp.kn * 3e-4 * 1.0)
    # mass is that of the ice each particle stands for (cell a^3 sqrt(3)/2)
    assert mp.mass == pytest.approx(917.0 * math.sqrt(3) / 2)
    assert mp.density * 4 / 3 * math.pi * mp.radius ** 3 == pytest.approx(mp.mass)


def test_local_damping_restitution():
    """Cundall damping D gives restitution sqrt((1-D)/(1+D)); the mapping inverts the dashpot's."""
    kn, m, c = 8e8, 800.0, 1e5
    D = material.local_damping_from_contact_damping(c, kn, m)
    zeta = c / (2 * math.sqrt(kn * m / 2))
    e = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert math.sqrt((1 - D) / (1 + D)) == pytest.approx(e)
    assert material.local_damping_from_contact_damping(0.0, kn, m) == 0.0
