"""Four bonded spheres, two triangles ABC and ABD whose shared bond AB is the long diagonal of
a rhombus (angles at C and D: 102.7 degrees each), at rest: one Delaunay flip, then free motion.

Run by tests/test_creep_flip.py as ``/usr/bin/python3 tests/flip_quad.py``.  Spheres of
diameter a = 1 m at A (0, 0), B (1.5, 0), C (0.75, 0.6), D (0.75, -0.6); every bond rests at
its current length (no force), so nothing moves until the flip.  The creep engine's flip pass
(melting and refreezing off) must replace AB by CD, bonded at its current length; then the
particles are stepped for 20000 steps.  Prints JSON: the bonds before and after, the largest
kinetic energy after the flip, the CD bond's normal force and whether it is still bonded at the
end (YADE's collider must not drop a bond between separated spheres).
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

R, E, rho, sig = 0.5, 1e9, 900.0, 1e6
mat = CohFrictMat(young=E, poisson=0.3, density=rho, frictionAngle=0.5, normalCohesion=sig, shearCohesion=sig,
                  isCohesive=True, fragile=True, momentRotationLaw=True, etaRoll=-1.0, etaTwist=-1.0,
                  label=ICE_LABEL)
O.materials.append(mat)
P = {"A": (0.0, 0.0), "B": (1.5, 0.0), "C": (0.75, 0.6), "D": (0.75, -0.6)}
ids = {k: O.bodies.append(utils.sphere((x, 0.0, z), R, material=mat)) for k, (x, z) in P.items()}
for b in O.bodies:
    b.state.blockedDOFs = "yXZ"            # 2D in the x-z plane, as the lattice scenes
ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [ip2], [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
             NewtonIntegrator(damping=0.0, gravity=(0, 0, 0))]
O.dt = 0.0
O.step()
for p, q in (("A", "B"), ("A", "C"), ("B", "C"), ("A", "D"), ("B", "D")):
    a, b = ids[p], ids[q]
    i = O.interactions[a, b] if O.interactions.has(a, b) else utils.createInteraction(a, b)
    i.phys.cohesionBroken = False
    i.phys.unp = i.geom.penetrationDepth       # at rest where it is
for i in O.interactions:
    i.phys.normalAdhesion, i.phys.shearAdhesion = 2e5, 2e5
creep.make_ductile(O, 4)
m = O.bodies[0].state.mass
kn = O.interactions[ids["A"], ids["C"]].phys.kn
O.dt = 0.1 * math.sqrt(m / kn)
O.step()


def bonds():
    return sorted("".join(sorted(k for k, v in ids.items() if v in (i.id1, i.id2)))
                  for i in O.interactions if i.isReal and not i.phys.cohesionBroken)


before = bonds()
ac = O.interactions[ids["A"], ids["C"]].phys
# the flip pass alone (called directly): no melting (A is then unused), no refreezing
eng = creep.Creep(O, n=4, a=2 * R, dim=2, rest_ref=2 * R, stiffness=(ac.kn, ac.ks, ac.kr, ac.ktw), E=E, V=1.0,
                  A=1e-20, K=1, refreeze_rate=0.0, melt=False, flip=0.1)
live = [i for i in O.interactions if i.isReal and not i.phys.cohesionBroken]
eng.flip(live)
ek, fn = 0.0, None
for k in range(20000):
    O.step()
    ek = max(ek, sum(0.5 * b.state.mass * b.state.vel.squaredNorm() for b in O.bodies))
cd = O.interactions[ids["C"], ids["D"]] if O.interactions.has(ids["C"], ids["D"]) else None
print(json.dumps({"before": before, "after": bonds(), "flipped": eng.flipped, "ek_max": ek,
                  "cd_bonded": bool(cd is not None and cd.isReal and not cd.phys.cohesionBroken),
                  "cd_fn": None if cd is None else cd.phys.normalForce.norm(),
                  "cd_length": (O.bodies[ids["C"]].state.pos - O.bodies[ids["D"]].state.pos).norm()}))
