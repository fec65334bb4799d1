"""Whether a bending moment can break a bond in YADE 2023.02a's ``Law2_ScGeom6D_CohFrictPhys_CohesionMoment``, as
engines/yade/block.py states ("moments never break a bond in this YADE version"; HiDEM's criterion has a bending
term, issue 16).

Run by tests/test_bond_bending.py as ``/usr/bin/python3 tests/moment_bonds.py``; prints one JSON object.

Two spheres of radius 0.5 m bonded in contact with the block's functors (``momentRotationLaw`` on, ``fragile``), held
in place and turned at equal and opposite angular velocities about y: no slip at the contact point, so the bond is
bent with no stretch and no shear.  Reported at a few relative rotations: whether the bond is intact, its bending
moment, its normal and shear forces, and the attributes YADE's bond physics has (a moment strength would be one).
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env  # noqa: E402


def bond_pair(O, w, dt):
    """The block's functors on the bodies already in ``O``, with no damping, and one step of ``dt`` that bonds the
    touching pair (cohesion set at that step only)."""
    ip2 = w.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)
    O.engines = [w.ForceResetter(), w.InsertionSortCollider([w.Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)]),
                 w.InteractionLoop([w.Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01)], [ip2],
                                   [w.Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
                 w.NewtonIntegrator(damping=0)]
    O.dt = dt
    O.step()
    ip2.setCohesionNow = False


def main():
    env.load(1)
    from yade import O, utils
    import yade.wrapper as w
    O.reset()
    m = O.materials.append(w.CohFrictMat(young=1e9, poisson=0.3, density=1000, frictionAngle=0.5, isCohesive=True,
                                         fragile=True, momentRotationLaw=True, normalCohesion=2e5, shearCohesion=7e4,
                                         alphaKr=2.0))
    b0 = O.bodies.append(utils.sphere((0, 0, 0), 0.5, material=m))
    b1 = O.bodies.append(utils.sphere((1, 0, 0), 0.5, material=m))
    w_rot = 1.0                                    # rad/s each way: the relative rotation grows at 2 rad/s
    for b, s in ((b0, 1.0), (b1, -1.0)):
        st = O.bodies[b].state
        st.blockedDOFs = "xyzXYZ"                  # velocities prescribed: none, and the spin about y
        st.angVel = (0, s * w_rot, 0)
    bond_pair(O, w, 1e-5)
    i = O.interactions[b0, b1]
    ph = i.phys
    out = {"phys_attributes": sorted(ph.dict().keys()), "kr": ph.kr, "normalAdhesion": ph.normalAdhesion,
           "shearAdhesion": ph.shearAdhesion, "stages": []}
    for target in (0.004, 0.04, 0.2):              # relative rotations [rad]: HiDEM's 0.05 a |dtheta| = eps_c a at
        while 2 * w_rot * O.time < target:         # eps_c = 2e-4 is 0.004 rad
            O.step()
        real = O.interactions.has(b0, b1) and O.interactions[b0, b1].isReal
        out["stages"].append({"rotation": 2 * w_rot * O.time, "real": bool(real),
                              "broken": bool(ph.cohesionBroken), "moment": ph.moment_bending.norm(),
                              "normal_force": ph.normalForce.norm(), "shear_force": ph.shearForce.norm()})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
