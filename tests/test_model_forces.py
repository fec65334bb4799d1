"""Water and dashpot forces as functions of arrays, against numbers they do not compute:
the volume of a spherical cap by numerical integration, Archimedes, and momentum conservation."""
import math

import numpy as np
import pytest

from engines.model.dashpot import dashpot_forces
from engines.model.water import buoyancy_drag, submerged_fraction


def cap_fraction_by_quadrature(depth, r, n=20001):
    """Submerged fraction of a sphere whose bottom is ``depth`` below the surface: the
    integral of pi (r^2 - y^2) over the submerged slices, by the trapezoidal rule."""
    h = min(max(depth, 0.0), 2 * r)
    y = np.linspace(-r, -r + h, n)
    slab = math.pi * (r * r - y * y)
    vol = float(((slab[1:] + slab[:-1]) * 0.5 * np.diff(y)).sum())
    return vol / (4.0 / 3.0 * math.pi * r ** 3)


@pytest.mark.parametrize("depth", [0.0, 0.1, 0.37, 0.5, 0.81, 1.0, 1.3])
def test_submerged_fraction_is_the_cap_volume(depth):
    r, level = 0.5, 10.0
    z = level - depth + r           # bottom of the sphere 'depth' below the surface
    assert submerged_fraction(np.array([z]), level, r)[0] == pytest.approx(
        cap_fraction_by_quadrature(depth, r), abs=1e-8)


def test_buoyancy_of_a_submerged_particle_is_archimedes():
    """Fully under water: rho_w g V upwards, whatever the sphere's radius (V is the volume the
    particle stands for); above the water: nothing; at rest: no drag."""
    V, rho_w, g = 0.866, 1028.0, 9.81
    pos = np.array([[0.0, 0.0, -5.0], [1.0, 0.0, 5.0]])
    F, f = buoyancy_drag(pos, np.zeros((2, 3)), 0.0, 0.5, V, 1.0, rho_w, g, np.array([0.0, 0.0, 1.0]), 1.0, False)
    assert F[0] == pytest.approx([0.0, 0.0, rho_w * g * V])
    assert F[1] == pytest.approx([0.0, 0.0, 0.0])
    assert list(f) == [1.0, 0.0]


def test_drag_is_quadratic_and_opposes_motion():
    """Under water, F_drag = -1/2 rho_w C_d A |v| v: doubling the speed quadruples it."""
    up = np.array([0.0, 0.0, 1.0])
    pos = np.array([[0.0, 0.0, -5.0]])
    F0, _ = buoyancy_drag(pos, None, 0.0, 0.5, 1.0, 2.0, 1000.0, 9.81, up, 0.8, False)
    for v in (0.3, 0.6):
        F, _ = buoyancy_drag(pos, np.array([[v, 0.0, 0.0]]), 0.0, 0.5, 1.0, 2.0, 1000.0, 9.81, up, 0.8, False)
        assert (F - F0)[0] == pytest.approx([-0.5 * 1000.0 * 0.8 * 2.0 * v * v, 0.0, 0.0])


def test_dashpot_conserves_momentum_and_damps_the_normal_velocity_only():
    rng = np.random.default_rng(3)
    x = rng.random((6, 3)) * 5
    v = rng.normal(size=(6, 3))
    pairs = np.array([[0, 1], [1, 2], [2, 3], [0, 4], [4, 5], [3, 5]])
    F = dashpot_forces(x, v, pairs, 2.0e4)
    assert np.abs(F.sum(0)).max() < 1e-9 * np.abs(F).max()      # internal forces: no net force
    # two particles closing along x at 3 m/s, and sliding past each other along y
    x2 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    F2 = dashpot_forces(x2, np.array([[1.5, 7.0, 0.0], [-1.5, -7.0, 0.0]]), np.array([[0, 1]]), 1e3)
    assert F2[0] == pytest.approx([-3e3, 0.0, 0.0])      # pushes i back, against the approach
    assert F2[1] == pytest.approx([3e3, 0.0, 0.0])


def test_full_dashpot_damps_the_whole_relative_velocity_and_not_a_translation():
    """Eq. 1's C' r_ij: the sliding pair is damped along y as well, the forces are internal, and a
    rigid translation of the whole cluster feels nothing."""
    x2 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    F2 = dashpot_forces(x2, np.array([[1.5, 7.0, 0.0], [-1.5, -7.0, 0.0]]), np.array([[0, 1]]), 1e3, full=True)
    assert F2[0] == pytest.approx([-3e3, -1.4e4, 0.0]) and F2[1] == pytest.approx([3e3, 1.4e4, 0.0])
    rng = np.random.default_rng(4)
    x = rng.random((6, 3)) * 5
    pairs = np.array([[0, 1], [1, 2], [2, 3], [0, 4], [4, 5], [3, 5]])
    F = dashpot_forces(x, rng.normal(size=(6, 3)), pairs, 2.0e4, full=True)
    assert np.abs(F.sum(0)).max() < 1e-9 * np.abs(F).max()
    assert np.abs(dashpot_forces(x, np.tile([0.3, -2.0, 1.0], (6, 1)), pairs, 2.0e4, full=True)).max() == 0.0
