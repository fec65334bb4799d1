"""Delaunay flips of relax-mode bonds (engines/model/creep.py flip_plan and split_reference;
engines/yade/creep.py Creep.flip, relax_flip).

References: the angles of a rhombus (the angle subtended at C by AB is 2 atan(half AB / distance
of C from AB)) decide by hand which diagonal is the Delaunay one; a body at rest with no load
stays at rest (the flip bonds the new diagonal where it is, so it adds no force and no energy);
the area of a quadrilateral does not depend on which diagonal splits it (shoelace formula), so
the flip must leave A's and B's rest-area ratios as they were.
"""
import json
import math
import os
import subprocess

import numpy as np
import pytest

from conftest import PY, ROOT
from engines.model import creep

A0 = math.sqrt(3.0) / 4.0          # reference triangle area of the a = 1 lattice


def test_flip_replaces_the_long_diagonal_without_a_kick():
    p = subprocess.run([PY, os.path.join(ROOT, "tests", "flip_quad.py")], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"), cwd=ROOT)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["before"] == ["AB", "AC", "AD", "BC", "BD"]
    assert r["flipped"] == 1 and r["after"] == ["AC", "AD", "BC", "BD", "CD"]
    assert r["cd_bonded"]                       # YADE keeps a bond between separated spheres
    assert abs(r["cd_length"] - 1.2) < 1e-9     # nothing moved ...
    assert r["ek_max"] < 1e-12 and r["cd_fn"] < 1e-6   # ... and nothing was loaded


def rhombus(h):
    """A (0, 0), B (1.5, 0), C (0.75, h), D (0.75, -h) (ids 0-3), bonds AB first, at rest."""
    pos = np.array([(0.0, 0.0), (1.5, 0.0), (0.75, h), (0.75, -h)])
    ij = np.array([(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)])
    L = np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)
    return pos, ij, L


def plan(pos, ij, L, flip_angle, touching=None):
    tri = creep.bonded_triangles(ij, len(pos))
    touching = np.zeros(len(ij), bool) if touching is None else touching
    return creep.flip_plan(ij, tri, pos, L, touching, flip_angle)


def test_rhombus_flips_its_long_diagonal():
    pos, ij, L = rhombus(0.6)
    assert 4 * math.atan(0.75 / 0.6) > math.pi + 0.1         # hand: 205.4 degrees at C and D
    (k, a, b, c, d, lengths), = plan(pos, ij, L, 0.1)
    assert k == 0 and {a, b} == {0, 1} and {c, d} == {2, 3}
    side = math.sqrt(0.75 ** 2 + 0.6 ** 2)
    assert np.allclose(lengths, [1.5, side, side, side, side, 1.2], rtol=1e-12)


def test_delaunay_rhombus_and_the_hysteresis_are_left_alone():
    assert plan(*rhombus(1.0), 0.0) == []                    # angles 2 atan(0.75) = 73.7 degrees each
    pos, ij, L = rhombus(0.72)
    margin = 4 * math.atan(0.75 / 0.72) - math.pi             # hand: 0.0817 rad past the Delaunay limit
    assert 0.05 < margin < 0.1
    assert plan(pos, ij, L, 0.1) == []                       # inside the hysteresis: no ping-pong
    assert len(plan(pos, ij, L, 0.05)) == 1


def test_bonded_other_diagonal_or_touching_bond_is_not_flipped():
    pos, ij, L = rhombus(0.6)
    assert plan(pos, np.vstack([ij, [(2, 3)]]), np.append(L, 1.2), 0.1) == []
    touching = np.zeros(len(ij), bool)
    touching[0] = True                                       # AB's spheres touch
    assert plan(pos, ij, L, 0.1, touching) == []


@pytest.mark.parametrize("dist, flipped", [(0.1, (0, 1)), (0.03, (1, 2))])
def test_a_triangle_takes_part_in_one_flip_the_largest(dist, flipped):
    """Rhombus ABCD plus E at ``dist`` outside BC's midpoint: AB (angles 2 x 102.7 degrees) and
    BC (38.7 degrees at A plus 2 atan(0.48 / dist) at E) both violate Delaunay and share ABC;
    only the one with the larger angle sum flips (hand: BC's sums to 195.2 / 211.5 degrees)."""
    pos, ij, L = rhombus(0.6)
    mid, normal = np.array([1.125, 0.3]), np.array([0.6, 0.75]) / math.hypot(0.6, 0.75)
    pos = np.vstack([pos, mid + dist * normal])
    ij = np.vstack([ij, [(1, 4), (2, 4)]])
    L = np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)
    bc = math.atan(0.6 / 0.75) + 2 * math.atan(0.5 * math.hypot(0.75, 0.6) / dist)
    assert (bc > 4 * math.atan(0.75 / 0.6)) == (flipped == (1, 2))
    (k, a, b, c, d, _), = plan(pos, ij, L, 0.05)
    assert tuple(sorted(ij[k].tolist())) == flipped and {a, b} == set(flipped)


def shoelace(p):
    x, y = np.asarray(p).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_flip_keeps_the_quadrilaterals_area_ratio():
    """A and B keep their ratio exactly; C and D, which each had one of the two old triangles,
    get the quadrilateral's (a particle's ratio can only see the triangles it belongs to)."""
    # an irregular convex quadrilateral A B C D (ids 0 1 2 3), diagonal AB first, then CD
    pos = np.array([(0.0, 0.0), (1.5, 0.0), (0.5, 0.7), (0.9, -0.5)])
    before = np.array([(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)])
    after = np.array([(2, 3), (0, 2), (1, 2), (0, 3), (1, 3)])
    length = lambda ij: np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)    # noqa: E731 (at rest)
    quad = shoelace(pos[[0, 3, 1, 2]])
    assert quad == pytest.approx(0.5 * (1.5 * 0.7 + 1.5 * 0.5), rel=1e-12)       # hand: ABC + ABD
    r0 = creep.area_ratios(creep.bonded_triangles(before, 4), length(before), 4, A0)
    assert np.allclose(r0, [quad / (2 * A0), quad / (2 * A0), 0.75 * 0.7 / A0, 0.75 * 0.5 / A0], rtol=1e-12)
    Lb = length(before)
    acd, bcd = creep.split_reference(2 * A0, Lb[1], Lb[3], Lb[2], Lb[4], float(np.linalg.norm(pos[2] - pos[3])))
    assert acd + bcd == pytest.approx(2 * A0, rel=1e-12)                         # the quadrilateral's reference
    assert acd / bcd == pytest.approx(shoelace(pos[[0, 3, 2]]) / shoelace(pos[[1, 2, 3]]), rel=1e-12)
    tri = creep.bonded_triangles(after, 4)
    tri_ref = {(0, 2, 3): acd, (1, 2, 3): bcd}
    ref = creep.reference_areas(tri, tri_ref, A0)
    r1 = creep.area_ratios(tri, length(after), 4, A0, ref)
    assert np.allclose(r1, quad / (2 * A0), rtol=1e-12)
    # without the shared-out references A's and B's ratios jump with the new triangles' sizes
    r2 = creep.area_ratios(tri, length(after), 4, A0)
    assert abs(r2[0] / r0[0] - 1.0) > 0.02 and abs(r2[1] / r0[1] - 1.0) > 0.02


def test_with_flips_one_melt_moves_a_rest_length_by_at_most_the_bound():
    """With flips on, keep_area's correction per melt is clipped to AREA_STEP_MAX."""
    pos = np.array([(0.0, 0.0), (1.5, 0.0), (0.5, 0.7), (0.9, -0.5)])
    ij = np.array([(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)])
    L = 0.9 * np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)     # rest area 19 % short
    tri, hit = creep.bonded_triangles(ij, 4), np.arange(len(ij))
    f_free = (1.0 - creep.keep_area(ij, 1.0 - L, hit, tri, 1.0, 4, A0)) / L
    f_bounded = (1.0 - creep.keep_area(ij, 1.0 - L, hit, tri, 1.0, 4, A0, step_max=creep.AREA_STEP_MAX)) / L
    assert (f_free > 1.0 + 10 * creep.AREA_STEP_MAX).all()
    assert np.allclose(f_bounded, 1.0 + creep.AREA_STEP_MAX, rtol=0, atol=1e-12)
