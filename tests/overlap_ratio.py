"""What YADE 2023.02a's ``utils.maxOverlapRatio`` measures, as the records that follow the bonds
(engines/run/runner.py ``_follow_scan``) rely on.

Run by tests/test_record_follow.py as ``/usr/bin/python3 tests/overlap_ratio.py``; prints one JSON object.

Fixed bodies with the block's functors (``Ig2_Sphere_Sphere_ScGeom6D``, ``Ig2_Box_Sphere_ScGeom6D``, no
cohesion), placed at known overlaps and stepped once so that their contacts are real:
- ``unequal``: spheres of radii 0.5 and 1 m overlapping by 0.01 m, alone;
- ``box``: a sphere of radius 0.5 m sunk 0.05 m into a box, alone;
- ``both``: the two together, far apart, with ``wall_overlap`` (engines/yade/block.py) on the box.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env  # noqa: E402
from engines.yade.block import wall_overlap  # noqa: E402


def scene(O, utils, w, spheres, box):
    """Bodies: ``spheres`` [(centre, radius)], then the box (top at z = 0) if ``box``; stepped once."""
    O.reset()
    m = O.materials.append(w.CohFrictMat(young=1e9, poisson=0.3, density=1000, frictionAngle=0.5,
                                         isCohesive=False))
    for c, r in spheres:
        O.bodies.append(utils.sphere(c, r, material=m, fixed=True))
    if box:
        O.bodies.append(utils.box((0, 0, -1), (5, 5, 1), material=m, fixed=True))
    O.engines = [w.ForceResetter(), w.InsertionSortCollider([w.Bo1_Sphere_Aabb(), w.Bo1_Box_Aabb()]),
                 w.InteractionLoop([w.Ig2_Sphere_Sphere_ScGeom6D(), w.Ig2_Box_Sphere_ScGeom6D()],
                                   [w.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                                   [w.Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
                 w.NewtonIntegrator(damping=0)]
    O.dt = 1e-6
    O.step()
    return {"real": O.interactions.countReal(), "max_overlap_ratio": float(utils.maxOverlapRatio()),
            "pen": [float(i.geom.penetrationDepth) for i in O.interactions if i.isReal]}


def main():
    env.load(1)
    from yade import O, utils
    import yade.wrapper as w
    pair = [((0, 0, 5), 0.5), ((1.49, 0, 5), 1.0)]          # centre distance 1.49 = 0.5 + 1 - 0.01
    sunk = [((3, 0, 0.45), 0.5)]                            # bottom at z = -0.05, the box's top at 0
    out = {"unequal": scene(O, utils, w, pair, False), "box": scene(O, utils, w, sunk, True),
           "both": scene(O, utils, w, pair + sunk, True)}
    out["both"]["wall_overlap"] = wall_overlap(O, [3], [0.5, 1.0, 0.5])
    print(json.dumps(out))


if __name__ == "__main__":
    main()
