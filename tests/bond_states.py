"""What YADE 2023.02a does to a bond's interaction when the bond breaks, as the records that follow the
bonds (engines/yade/block.py ``FollowedBonds``) rely on.

Run by tests/test_record_follow.py as ``/usr/bin/python3 tests/bond_states.py``; prints one JSON object.

Four spheres of radius 0.5 m with the block's functors (``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` bonding
at the first step only, ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment``, fragile bonds): pair A is pulled
apart along its axis (a tensile break), pair B is sheared across it while held together (a shear break), and
pair A is then pushed back into contact (a new touch on the same pair).  Reports, after each stage, the
interactions' states (``iterMadeReal`` included) and what ``FollowedBonds.intact`` says of the two bonds it listed at
the start.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env  # noqa: E402
from engines.yade.block import FollowedBonds  # noqa: E402


def main():
    env.load(1)
    from yade import O, utils
    from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                              Ig2_Sphere_Sphere_ScGeom6D, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                              Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator)
    O.reset()
    m = O.materials.append(CohFrictMat(young=1e9, poisson=0.3, density=1000, frictionAngle=0.5, isCohesive=True,
                                       normalCohesion=1e5, shearCohesion=1e5, momentRotationLaw=False))
    a0 = O.bodies.append(utils.sphere((0, 0, 0), 0.5, material=m, fixed=True))
    a1 = O.bodies.append(utils.sphere((1, 0, 0), 0.5, material=m))
    b0 = O.bodies.append(utils.sphere((0, 3, 0), 0.5, material=m, fixed=True))
    b1 = O.bodies.append(utils.sphere((0.999, 3, 0), 0.5, material=m))
    ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01)], [ip2],
                                 [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
                 NewtonIntegrator(damping=0)]
    O.dt = 1e-6
    O.step()
    ip2.setCohesionNow = False
    f = FollowedBonds(O, 4)
    out = {"registry": f.ij.tolist(), "start": f.intact().tolist(), "born": f.born.tolist()}
    A, B = O.interactions[a0, a1], O.interactions[b0, b1]
    O.bodies[a1].state.vel = (5, 0, 0)           # along the axis: tension
    O.bodies[b1].state.blockedDOFs = "x"         # held at its overlap, moved across: shear
    O.bodies[b1].state.vel = (0, 0, 3)
    O.run(3000, True)
    out["after"] = {"A_phys_none": A.phys is None, "A_real": A.isReal, "A_made": A.iterMadeReal,
                    "B_made": B.iterMadeReal,
                    "B_real": B.isReal, "B_broken": bool(B.phys.cohesionBroken) if B.phys is not None else None,
                    "flags": f.intact().tolist(), "countReal": O.interactions.countReal()}
    s = O.bodies[a1].state                       # the pulled sphere pushed back into touch
    s.vel = (0, 0, 0)
    s.pos = (0.999, 0, 0)
    O.run(5, True)
    again = O.interactions[a0, a1] if O.interactions.has(a0, a1) else None
    out["retouch"] = {"real": bool(again is not None and again.isReal),
                      "new_phys_broken": bool(again.phys.cohesionBroken) if again is not None and again.isReal
                      else None,
                      "made": again.iterMadeReal if again is not None else None,
                      "flags": f.intact().tolist()}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
