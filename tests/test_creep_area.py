"""relax_volume=area (engines/creep.py, Creep.keep_area): exact cases.

Reference: Heron's formula.  A hexagonal patch of the triangular lattice whose
bond rest lengths are all scaled by s has every triangle's rest area scaled by
s^2, so the correction (r_i r_j)^(-1/4) with r = s^2 restores the lattice length
a exactly; an area-preserving (det = 1) affine shear changes the lengths but no
area, so nothing is corrected.
"""
import math

import numpy as np
import pytest

from engines.yade.creep import Creep

A = 1.0


def patch():
    """Centre particle 0 and its six neighbours; 12 bonds, 6 triangles."""
    pos = [(0.0, 0.0)] + [(A * math.cos(k * math.pi / 3), A * math.sin(k * math.pi / 3)) for k in range(6)]
    bonds = [(0, k) for k in range(1, 7)] + [(k, k % 6 + 1) for k in range(1, 7)]
    return np.array(pos), np.array([tuple(sorted(b)) for b in bonds])


def creep_stub(n):
    c = object.__new__(Creep)
    c.rest_ref, c.a, c.n = A, A, n      # touching lattice: rest reference 2R = a
    c._tri_key, c._tri, c._tri_ref, c.flip_angle = None, None, {}, 0.0
    return c


@pytest.mark.parametrize("s", [0.9, 0.97, 1.05])
def test_uniform_scaling_is_undone(s):
    pos, ij = patch()
    c = creep_stub(len(pos))
    assert len(c.triangles(ij)) == 6
    unp = np.full(len(ij), A - s * A)            # rest lengths L0 = rest_ref - unp = s a
    new = c.keep_area(ij, unp.copy(), np.arange(len(ij)))
    assert np.allclose(A - new, A, rtol=1e-12)


def test_area_preserving_shear_is_left_alone():
    pos, ij = patch()
    F = np.array([[1.0, 0.1], [0.0, 1.0]])       # simple shear, det F = 1
    p = pos @ F.T
    L = np.linalg.norm(p[ij[:, 1]] - p[ij[:, 0]], axis=1)
    c = creep_stub(len(pos))
    unp = A - L
    new = c.keep_area(ij, unp.copy(), np.arange(len(ij)))
    assert np.allclose(new, unp, atol=1e-12)
