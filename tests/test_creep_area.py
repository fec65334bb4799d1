"""The area maths of relax_volume=area (engines/model/creep.py): triangle areas, the bonded
triangles of a bond graph, particles' rest-area ratios and keep_area's correction.

References: hand-computed triangle areas (3-4-5 right triangle: 6; equilateral of side s:
s^2 sqrt(3)/4); the triangles of a hexagonal patch and of a square with and without a diagonal
counted by hand; a hexagonal patch whose rest lengths are all scaled by s has every triangle's
area scaled by s^2, so the correction (r_i r_j)^(-1/4) with r = s^2 restores the lattice length
a exactly and with it the patch's area 6 a^2 sqrt(3)/4; an area-preserving (det = 1) shear
changes the lengths but no area, so nothing is corrected.
"""
import math

import numpy as np
import pytest

from engines.model import creep

A = 1.0
A0 = math.sqrt(3.0) / 4.0          # area of the a = 1 lattice's triangle (hand)


def patch():
    """Centre particle 0 and its six neighbours; 12 bonds, 6 triangles."""
    pos = [(0.0, 0.0)] + [(A * math.cos(k * math.pi / 3), A * math.sin(k * math.pi / 3)) for k in range(6)]
    bonds = [(0, k) for k in range(1, 7)] + [(k, k % 6 + 1) for k in range(1, 7)]
    return np.array(pos), np.array([tuple(sorted(b)) for b in bonds])


def test_heron_hand_computed_areas():
    assert creep.heron(3.0, 4.0, 5.0) == pytest.approx(6.0, rel=1e-15)
    assert creep.heron(2.0, 2.0, 2.0) == pytest.approx(math.sqrt(3.0), rel=1e-15)
    # arrays; a flat triangle and one violating the triangle inequality have no area
    got = creep.heron(np.array([5.0, 1.0, 1.0]), np.array([5.0, 2.0, 1.0]), np.array([6.0, 3.0, 3.0]))
    assert np.allclose(got, [12.0, 0.0, 0.0], rtol=1e-15, atol=0)
    assert creep.lattice_triangle_area(2.0) == pytest.approx(math.sqrt(3.0), rel=1e-15)


def test_bonded_triangles_counted_by_hand():
    pos, ij = patch()
    tri = creep.bonded_triangles(ij, len(pos))
    hand = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5), (0, 5, 6), (0, 1, 6)]
    assert sorted(tuple(sorted(t[3:])) for t in tri.tolist()) == sorted(hand)
    for t in tri.tolist():                       # edges ab, bc, ca are the bonds between the vertices
        a, b, c = t[3:]
        for e, (p, q) in zip(t[:3], ((a, b), (b, c), (c, a))):
            assert sorted(ij[e].tolist()) == sorted((p, q))
    ring = np.array([(0, 1), (1, 2), (2, 3), (0, 3)])
    assert creep.bonded_triangles(ring, 4).shape == (0, 6)          # a square without a diagonal
    diag = np.vstack([ring, [(0, 2)]])
    assert sorted(tuple(sorted(t[3:])) for t in creep.bonded_triangles(diag, 4).tolist()) == [(0, 1, 2), (0, 2, 3)]


def test_area_ratios_of_a_right_triangle():
    """Legs 1, hypotenuse sqrt(2): area 1/2, so its vertices' ratio is (1/2) / a0; particle 3
    is in no triangle (ratio 1); with a reference area of 1/4 the ratio is 2."""
    ij = np.array([(0, 1), (1, 2), (0, 2)])
    L = np.array([1.0, 1.0, math.sqrt(2.0)])
    tri = creep.bonded_triangles(ij, 4)
    assert np.allclose(creep.area_ratios(tri, L, 4, A0), [0.5 / A0] * 3 + [1.0], rtol=1e-12)
    assert np.allclose(creep.area_ratios(tri, L, 4, A0, ref=np.array([0.25])), [2.0, 2.0, 2.0, 1.0], rtol=1e-12)
    # a flattened triangle: the ratio is bounded below
    assert np.allclose(creep.area_ratios(tri, np.array([1.0, 1.0, 2.0]), 4, A0)[:3], creep.RATIO_MIN)


@pytest.mark.parametrize("s", [0.9, 0.97, 1.05])
def test_uniform_scaling_is_undone(s):
    pos, ij = patch()
    tri = creep.bonded_triangles(ij, len(pos))
    unp = np.full(len(ij), A - s * A)            # rest lengths L0 = rest_ref - unp = s a
    new = creep.keep_area(ij, unp.copy(), np.arange(len(ij)), tri, A, len(pos), A0)
    L = A - new
    assert np.allclose(L, A, rtol=1e-12)
    area = creep.heron(L[tri[:, 0]], L[tri[:, 1]], L[tri[:, 2]]).sum()
    assert area == pytest.approx(6 * A0, rel=1e-12)      # the patch's area is back


def test_only_melted_bonds_are_corrected():
    pos, ij = patch()
    tri = creep.bonded_triangles(ij, len(pos))
    unp = np.full(len(ij), 0.1)                  # rest lengths 0.9 a
    hit = np.array([0, 7])
    new = creep.keep_area(ij, unp.copy(), hit, tri, A, len(pos), A0)
    rest = np.setdiff1d(np.arange(len(ij)), hit)
    assert np.allclose(new[rest], unp[rest], rtol=0, atol=1e-15)     # (round-off of 1 - 0.9: not exact)
    assert (A - new[hit] > 0.9 + 1e-3).all()     # the melted ones lengthen towards a


def test_area_preserving_shear_is_left_alone():
    pos, ij = patch()
    F = np.array([[1.0, 0.1], [0.0, 1.0]])       # simple shear, det F = 1
    p = pos @ F.T
    L = np.linalg.norm(p[ij[:, 1]] - p[ij[:, 0]], axis=1)
    unp = A - L
    new = creep.keep_area(ij, unp.copy(), np.arange(len(ij)), creep.bonded_triangles(ij, len(pos)), A, len(pos), A0)
    assert np.allclose(new, unp, atol=1e-12)
    assert not np.allclose(L, A, atol=1e-3)      # (the shear did change the lengths)


# --- relax_volume=isotropic: the area restored through every bond of the touched particles ------

def test_isotropic_rule_undoes_a_uniform_scaling_from_one_melted_bond():
    """One melted bond at the centre touches particles 0 and 1; the bonds of those two particles
    are all scaled, so the centre particle's six triangles get the lattice area back exactly."""
    pos, ij = patch()
    tri = creep.bonded_triangles(ij, len(pos))
    unp = np.full(len(ij), A - 0.9 * A)          # rest lengths 0.9 a: area ratio 0.81 everywhere
    new = creep.keep_area_isotropic(ij, unp.copy(), np.array([0]), tri, A, len(pos), A0)
    L = A - new
    ratio0 = creep.area_ratios(tri, L, len(pos), A0)[0]
    assert 0.85 < ratio0 < 1.0                    # the centre's defect shrinks (its rim is untouched)
    # a bond between two touched particles is scaled by 1/0.9: back to a
    k01 = [k for k, (i, j) in enumerate(ij.tolist()) if (i, j) == (0, 1)][0]
    assert L[k01] == pytest.approx(A, rel=1e-12)
    # bonds of untouched particles only keep their length
    far = [k for k, (i, j) in enumerate(ij.tolist()) if 0 not in (i, j) and 1 not in (i, j)]
    assert np.allclose(L[far], 0.9 * A, rtol=1e-12)


def test_isotropic_rule_adds_no_shear_and_leaves_areas_alone():
    """An area-preserving shear of the rest lengths: nothing to restore, nothing changes; and a
    uniform scaling of a patch whose particles are all touched is undone on every bond."""
    pos, ij = patch()
    tri = creep.bonded_triangles(ij, len(pos))
    F = np.array([[1.0, 0.1], [0.0, 1.0]])
    p = pos @ F.T
    unp = A - np.linalg.norm(p[ij[:, 1]] - p[ij[:, 0]], axis=1)
    new = creep.keep_area_isotropic(ij, unp.copy(), np.arange(len(ij)), tri, A, len(pos), A0)
    assert np.allclose(new, unp, atol=1e-12)
    unp = np.full(len(ij), A - 0.95 * A)
    L = A - creep.keep_area_isotropic(ij, unp.copy(), np.arange(len(ij)), tri, A, len(pos), A0)
    # the rim particles have 3 triangles, the centre 6, all at ratio 0.95^2: every bond back to a
    assert np.allclose(L, A, rtol=1e-12)
