"""Delaunay flips of relax-mode bonds (engines/creep.py, relax_flip).

References: a body at rest with no load stays at rest (the flip bonds the new diagonal where it
is, so it adds no force and no energy), and the area of a quadrilateral does not depend on which
diagonal splits it (Heron's formula), so the flip must leave every particle's rest-area ratio,
and hence keep_area's correction, as it was.
"""
import json
import math
import os
import subprocess

import numpy as np

from conftest import PY, ROOT
from engines.yade.creep import Creep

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


def stub(n):
    c = object.__new__(Creep)
    c.rest_ref, c.a, c.n = 1.0, 1.0, n
    c._tri_key, c._tri, c._tri_ref, c.flip_angle = None, None, {}, 0.0
    return c


def ratios(c, pos, ij):
    L = np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)       # bonds at rest where they are
    return c.area_ratios(c.triangles(ij), L)


def test_flip_keeps_the_quadrilaterals_area_ratio():
    """A and B keep their ratio exactly; C and D, which each had one of the two old triangles,
    get the quadrilateral's (a particle's ratio can only see the triangles it belongs to)."""
    # an irregular convex quadrilateral A B C D (ids 0 1 2 3), diagonal AB first, then CD
    pos = np.array([(0.0, 0.0), (1.5, 0.0), (0.5, 0.7), (0.9, -0.5)])
    before = np.array([(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)])
    after = np.array([(2, 3), (0, 2), (1, 2), (0, 3), (1, 3)])
    c = stub(4)
    r0 = ratios(c, pos, before)
    quad = 0.5 * (1.5 * 0.7 + 1.5 * 0.5)                           # area of ABC + ABD
    assert np.allclose(r0, [quad / (2 * A0), quad / (2 * A0), 0.75 * 0.7 / A0, 0.75 * 0.5 / A0], rtol=1e-12)
    d = lambda p, q: float(np.linalg.norm(pos[p] - pos[q]))     # noqa: E731
    c._split_ref(0, 1, 2, 3, d(0, 1), d(0, 2), d(0, 3), d(1, 2), d(1, 3), d(2, 3))
    assert math.isclose(sum(c._tri_ref.values()), 2 * A0, rel_tol=1e-12)   # the quadrilateral's reference
    r1 = ratios(c, pos, after)
    assert np.allclose(r1, quad / (2 * A0), rtol=1e-12)
    # without the shared-out references A's and B's ratios jump with the new triangles' sizes
    r2 = ratios(stub(4), pos, after)
    assert abs(r2[0] / r0[0] - 1.0) > 0.02 and abs(r2[1] / r0[1] - 1.0) > 0.02


def test_with_flips_one_melt_moves_a_rest_length_by_at_most_the_bound():
    """With flips on, keep_area's correction per melt is clipped to AREA_STEP_MAX (the Fig. 4
    block went unstable at 4.0-4.8 yr without the bound: README)."""
    from engines.yade.creep import AREA_STEP_MAX
    pos = np.array([(0.0, 0.0), (1.5, 0.0), (0.5, 0.7), (0.9, -0.5)])
    ij = np.array([(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)])
    L = 0.9 * np.linalg.norm(pos[ij[:, 1]] - pos[ij[:, 0]], axis=1)     # rest area 19 % short
    free, bounded = stub(4), stub(4)
    bounded.flip_angle = 0.05
    f_free = (1.0 - free.keep_area(ij, 1.0 - L, np.arange(len(ij)))) / L
    f_bounded = (1.0 - bounded.keep_area(ij, 1.0 - L, np.arange(len(ij)))) / L
    assert (f_free > 1.0 + 10 * AREA_STEP_MAX).all()
    assert np.allclose(f_bounded, 1.0 + AREA_STEP_MAX, rtol=0, atol=1e-12)
