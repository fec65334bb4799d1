"""One bond under HiDEM's rule (engines/yade/bending_fracture.py) and under YADE's own law, pulled, bent and sheared.

Run by tests/test_bending_fracture.py as ``/usr/bin/python3 tests/hidem_pair.py``; prints one JSON object.

Two spheres of radius 0.5 m bonded in contact with the block's functors (``momentRotationLaw`` on, ``fragile``,
eps_c = 2e-4: normal adhesion kn eps_c a, shear adhesion 0.35 of it), their velocities prescribed:
  * pull: sphere 1 moves away along the bond at 1e-3 m/s, no rotation;
  * bend: the two spheres turn about y at +-0.05 rad/s, no translation (no stretch, no shear at the contact);
  * shear: sphere 1 moves across the bond (along z) at 1e-3 m/s, no rotation.
Each case runs once under YADE's law and once with the law's adhesions held and the engine breaking the bond, and
reports the time at which the bond broke (None if it did not by the end) with the bond's stretch, relative rotation
and transverse offset at that time.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env  # noqa: E402
from moment_bonds import bond_pair  # noqa: E402  (tests/: the script's own folder)

E, EPS_C, R = 1e9, 2e-4, 0.5
T_END = {"pull": 0.4, "bend": 0.4, "shear": 1.0}


def run(case, rule):
    from yade import O, utils
    import yade.wrapper as w
    from engines.yade.bending_fracture import BendingFracture
    O.reset()
    m = O.materials.append(w.CohFrictMat(young=E, poisson=0.3, density=1000, frictionAngle=0.5, isCohesive=True,
                                         fragile=True, momentRotationLaw=True, normalCohesion=1e30, shearCohesion=1e30,
                                         alphaKr=2.0))
    b0 = O.bodies.append(utils.sphere((0, 0, 0), R, material=m))
    b1 = O.bodies.append(utils.sphere((2 * R, 0, 0), R, material=m))
    for b in (b0, b1):
        O.bodies[b].state.blockedDOFs = "xyzXYZ"
    if case == "pull":
        O.bodies[b1].state.vel = (1e-3, 0, 0)
    elif case == "shear":
        O.bodies[b1].state.vel = (0, 0, 1e-3)
    else:
        O.bodies[b0].state.angVel = (0, 0.05, 0)
        O.bodies[b1].state.angVel = (0, -0.05, 0)
    bond_pair(O, w, 1e-4)
    ph = O.interactions[b0, b1].phys
    ph.normalAdhesion = ph.kn * EPS_C * 2 * R          # the block's strengths (engines/model/material.py)
    ph.shearAdhesion = 0.35 * ph.normalAdhesion
    strength = {"normal_adhesion": ph.normalAdhesion, "shear_adhesion": ph.shearAdhesion, "kn": ph.kn, "ks": ph.ks}
    f = None
    if rule == "hidem":
        f = BendingFracture(O, 2, 0.05)
        f.hold()
    x0 = [tuple(O.bodies[b].state.pos) for b in (b0, b1)]
    broke = None
    while O.time < T_END[case]:
        if f is not None:
            f.step()
        O.step()
        i = O.interactions[b0, b1] if O.interactions.has(b0, b1) else None
        if i is None or not i.isReal or i.phys is None or i.phys.cohesionBroken:
            p0, p1 = (O.bodies[b].state.pos for b in (b0, b1))
            th = 2 * 0.05 * O.time if case == "bend" else 0.0
            broke = {"t": O.time, "stretch": (p1 - p0).norm() - 2 * R, "rotation": th,
                     "offset": p1[2] - x0[1][2]}
            break
    return {"broke": broke, **strength}


def main():
    env.load(1)
    out = {case: {rule: run(case, rule) for rule in ("yade", "hidem")} for case in ("pull", "bend", "shear")}
    out["eps_c"], out["a"], out["dt"] = EPS_C, 2 * R, 1e-4
    print(json.dumps(out))


if __name__ == "__main__":
    main()
