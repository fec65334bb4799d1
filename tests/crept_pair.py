"""Two bonded spheres whose bond has crept to a rest overlap, pulled apart until it breaks.

Run by tests/test_creep_fracture.py as ``/usr/bin/python3 tests/crept_pair.py MODE`` (MODE
``law``: YADE's fragile bond; ``pass``: engines/yade/creep.py's ductile bonds broken at the creep
pass).  Sphere 1 is fixed, sphere 2 moves along x only, starting at v0 away from sphere 1
with the bond resting at an overlap of 0.2 R (a bond crept in compression).  Prints JSON: the
kinetic energy at the start and once the spheres are apart, and whether the bond broke.
Nothing else acts, so the final kinetic energy can only be below the initial one.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env as yade_env  # noqa: E402

yade_env.load(1)
from yade import O, utils  # noqa: E402
from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,  # noqa: E402
                          InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                          Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator)

from engines.yade import creep  # noqa: E402
from engines.yade.block import ICE_LABEL  # noqa: E402

mode = sys.argv[1]
R, E, rho, sig = 0.5, 1e9, 900.0, 1e6
mat = CohFrictMat(young=E, poisson=0.3, density=rho, frictionAngle=0.5, normalCohesion=sig, shearCohesion=sig,
                  isCohesive=True, fragile=True, momentRotationLaw=True, etaRoll=-1.0, etaTwist=-1.0,
                  label=ICE_LABEL)
O.materials.append(mat)
overlap = 0.2 * R
O.bodies.append([utils.sphere((0, 0, 0), R, fixed=True, material=mat),
                 utils.sphere((2 * R - overlap, 0, 0), R, material=mat)])
O.bodies[1].state.blockedDOFs = "yzXYZ"
ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [ip2], [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
             NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
m = O.bodies[1].state.mass
O.dt = 0.0
O.step()                                   # bond the pair
i = O.interactions[0, 1]
i.phys.unp = i.geom.penetrationDepth      # crept: at rest at the overlap
i.phys.normalForce = (0, 0, 0)
kn = i.phys.kn
O.dt = 0.1 * math.sqrt(m / kn)
K = 5
eng = None
if mode == "pass":
    creep.make_ductile(O, 2)
    # the pass alone: no melting (A is then unused), no refreezing
    eng = creep.Creep(O, n=2, a=2 * R, dim=3, rest_ref=2 * R, stiffness=(kn, i.phys.ks, i.phys.kr, i.phys.ktw),
                      E=E, V=1.0, A=1e-20, K=K, refreeze_rate=0.0, melt=False, fracture="pass")
# strength displacement adh/kn; v0 chosen so the kinetic energy is 4x the bond's elastic energy at strength
adh = i.phys.normalAdhesion
v0 = 2.0 * adh / math.sqrt(kn * m)
O.bodies[1].state.vel = (v0, 0, 0)
ek0 = 0.5 * m * v0 ** 2
broke, apart = False, False
for k in range(200000):
    O.step()
    if eng is not None and O.iter % K == 0:
        eng.step()
    if O.interactions.has(0, 1) and O.interactions[0, 1].isReal:
        broke = broke or O.interactions[0, 1].phys.cohesionBroken
    else:
        broke = True
    x = O.bodies[1].state.pos[0]
    if x > 2 * R + 0.1 * R:
        apart = True
        break
v = O.bodies[1].state.vel[0]
print(json.dumps({"mode": mode, "ek0": ek0, "ek": 0.5 * m * v ** 2, "v0": v0, "v": v, "broke": broke,
                  "apart": apart, "steps": k + 1, "fractured_by_pass": getattr(eng, "fractured", None)}))
