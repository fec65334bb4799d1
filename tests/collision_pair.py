"""Two ice particles in YADE, built with the project's material mapping: a head-on
collision (restitution) and a bonded pair pulled apart (fracture).

Run by tests/test_stiffness.py as ``/usr/bin/python3 tests/collision_pair.py JSON`` with JSON a
list of cases, each an object of keys:

``mode``   ``collide`` or ``pull``
``C``      contact damping C' [N s/m] (collide)
``a``      particle diameter [m] (default 1)
``eps_c``  bond fracture strain (default 3e-4)
``dt_frac`` time step as a fraction of sqrt(m/kn) (default 0.02)
``contact_stiffness`` engines/yade/contacts.soften's ratio, applied after the bonding step
           (default 1: unchanged)
``floor_kn``, ``floor_ks`` (``drop``) the soft floor's springs [N/m]

The materials are those engines/yade/block.py gives a block (``CohFrictMat`` from
``engines.model.material.micro_params`` at E = 1e9 Pa, rho = 917 kg/m^3, dim 2), and
the collision's only damping is NewtonIntegrator's local (Cundall) damping
``local_damping_from_contact_damping(C', kn, m)`` (as engines/run/setup.py sets it),
gravity off.

``bars``: two bonded bars of spheres along x (``n_short`` and ``n_long`` particles, bonded within
each bar at a zero-length step while the bars are apart, so no bond joins them; bonds made
unbreakable by a bond strain of 1), motion along x only; the short bar hits the long one, at rest,
at ``v`` [m/s] (default 0.1), after ``contacts.soften``.  Prints the largest tensile bond strain
(stretch over the bonded length) in the long bar over ``traversals`` times its length's
travel time at the chain's sound speed c1 = 2R sqrt(kn/m), and c1.

``drop``: one sphere falls at 1 m/s onto a soft floor box made as engines/yade/block.build makes
it (``material.floor_young``, ``floor_poisson``), after ``contacts.soften``; prints the
contact's stiffnesses as YADE made them.

``collide``: the spheres start a tenth of a radius apart and approach each other at
1 m/s each, along x (the line of centres), unbonded (no cohesion on new contacts);
prints the velocities before and after the contact and the measured restitution
(separation speed / approach speed).

``pull``: the spheres touch and are bonded (zero-length step, as block.bond does);
sphere 1 is fixed, sphere 2 is driven along x at a constant speed small enough that
the pull is quasi-static (1e-4 of the bond strain per step); prints the stretch
(centre distance minus the bonded distance) and the normal force at the last
intact step and the first broken one, and the force-stretch slope.
Prints one JSON line on stdout: the list of the cases' results.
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

from engines.model import material  # noqa: E402
from engines.yade import contacts  # noqa: E402
from yade.wrapper import Bo1_Box_Aabb, Ig2_Box_Sphere_ScGeom6D  # noqa: E402


def run(cfg):
    O.reset()
    mode = cfg["mode"]
    a = float(cfg.get("a", 1.0))
    eps_c = float(cfg.get("eps_c", 1.0 if mode == "bars" else 3e-4))
    E, RHO, SHEAR_RATIO, ALPHA_KR, SHEAR_STRENGTH = 1e9, 917.0, 1.0 / 13.0, 2.0, 1.0
    mp = material.micro_params(E, RHO, a, eps_c, 2, SHEAR_RATIO, ALPHA_KR, SHEAR_STRENGTH)
    C = float(cfg.get("C", 0.0))
    D = material.local_damping_from_contact_damping(C, mp.kn, mp.mass) if mode == "collide" else 0.0

    # the block's material, exactly as engines/yade/block.build makes it
    mat = CohFrictMat(young=mp.young, poisson=mp.poisson, density=mp.density, frictionAngle=math.atan(0.5),
                      isCohesive=True, fragile=True, momentRotationLaw=True, normalCohesion=mp.normal_cohesion,
                      shearCohesion=mp.shear_cohesion, alphaKr=ALPHA_KR, alphaKtw=ALPHA_KR, etaRoll=-1.0,
                      etaTwist=-1.0, label="ice")
    O.materials.append(mat)
    R = mp.radius
    vals = {"contact_stiffness": float(cfg.get("contact_stiffness", 1.0)), "floor": "none"}
    ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=(mode == "pull"), setCohesionOnNewContacts=False)
    law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment()
    newton = NewtonIntegrator(damping=D, dampGravity=False, gravity=(0, 0, 0))
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()], [ip2], [law]), newton]
    if mode == "drop":
        vals.update(floor="soft", floor_kn=float(cfg["floor_kn"]), floor_ks=float(cfg["floor_ks"]))
        Ef = material.floor_young(vals["floor_kn"], mp.young, R)
        fm = CohFrictMat(young=Ef, poisson=material.floor_poisson(vals["floor_ks"], Ef, mp.young, mp.poisson, R),
                         density=1000.0, frictionAngle=math.atan(0.5), isCohesive=False, momentRotationLaw=False,
                         label="floor")
        O.materials.append(fm)
        O.bodies.append(utils.sphere((0, 0, 1.1 * R), R, material=mat))
        O.bodies.append(utils.box((0, 0, -1.0), (10.0, 10.0, 1.0), fixed=True, material=fm))
        contacts.soften(O, mp, vals)
        O.bodies[0].state.vel = (0, 0, -1.0)
        O.dt = 0.02 * math.sqrt(O.bodies[0].state.mass / mp.kn)
        for k in range(200000):
            O.step()
            if O.interactions.has(0, 1) and O.interactions[0, 1].isReal:
                ph = O.interactions[0, 1].phys
                return {"mode": mode, "kn_yade": ph.kn, "ks_yade": ph.ks, "floor_kn": vals["floor_kn"],
                        "floor_ks": vals["floor_ks"]}
        return {"mode": mode, "kn_yade": None}
    if mode == "bars":
        return bars(cfg, mat, mp, vals, ip2, law)
    gap = 0.1 * R if mode == "collide" else 0.0
    O.bodies.append([utils.sphere((0, 0, 0), R, material=mat), utils.sphere((2 * R + gap, 0, 0), R, material=mat)])
    m = O.bodies[0].state.mass
    dt = float(cfg.get("dt_frac", 0.02)) * math.sqrt(m / mp.kn)
    out = {"mode": mode, "a": a, "mass": m, "kn_map": mp.kn, "R": R, "local_damping": D, "C": C, "dt": dt,
           "contact_stiffness": vals["contact_stiffness"]}

    if mode == "collide":
        for b in O.bodies:
            b.state.blockedDOFs = "yzXYZ"        # head-on: motion along the line of centres only
        v0 = 1.0
        O.bodies[0].state.vel = (v0, 0, 0)
        O.bodies[1].state.vel = (-v0, 0, 0)
        contacts.soften(O, mp, vals)
        O.dt = dt
        touched, steps_in_contact, kn_yade, bonded = False, 0, None, False
        for k in range(2000000):
            O.step()
            real = O.interactions.has(0, 1) and O.interactions[0, 1].isReal
            if real and O.interactions[0, 1].geom.penetrationDepth > 0:
                touched = True
                steps_in_contact += 1
                ph = O.interactions[0, 1].phys
                kn_yade = ph.kn
                bonded = bonded or not ph.cohesionBroken or ph.normalAdhesion > 0
            gap_now = O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0] - 2 * R
            if touched and gap_now > 0.05 * R:
                break
        v1, v2 = O.bodies[0].state.vel[0], O.bodies[1].state.vel[0]
        out.update(v_in=[v0, -v0], v_out=[v1, v2], restitution=(v2 - v1) / (2 * v0), kn_yade=kn_yade,
                   contact_time=steps_in_contact * dt, touched=touched, bonded=bonded,
                   momentum_out=m * (v1 + v2))
    else:
        O.dt = 0.0
        O.step()                                 # bond the pair (block.bond's zero-length step)
        ip2.setCohesionNow = False
        i = O.interactions[0, 1]
        i.phys.unp = i.geom.penetrationDepth     # at rest
        i.phys.normalForce = (0, 0, 0)
        contacts.soften(O, mp, vals)             # after bonding, as the scenes do
        d0 = O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0]
        O.bodies[0].state.blockedDOFs = "xyzXYZ"
        O.bodies[1].state.blockedDOFs = "xyzXYZ"  # driven: its velocity is imposed
        O.dt = dt
        vpull = 1e-4 * eps_c * a / dt            # 1e-4 of the breaking stretch per step
        O.bodies[1].state.vel = (vpull, 0, 0)
        last = None
        samples = []
        for k in range(2000000):
            # the step's force comes from the positions it starts with (leapfrog)
            d = O.bodies[1].state.pos[0] - O.bodies[0].state.pos[0]
            O.step()
            has = O.interactions.has(0, 1) and O.interactions[0, 1].isReal
            intact = has and not O.interactions[0, 1].phys.cohesionBroken
            if intact:
                f = float(O.interactions[0, 1].phys.normalForce.norm())   # tension: its magnitude
                last = (d - d0, f)
                if k % 100 == 0:
                    samples.append(last)
            else:
                # the law breaks the bond at the first step its tension exceeds the adhesion
                out.update(broke=True, stretch_at_break=last[0], force_at_break=last[1], stretch_first_broken=d - d0,
                           steps=k + 1, stretch_per_step=vpull * dt)
                break
        else:
            out.update(broke=False)
        s = [p for p in samples if p[0] > 0]
        out["kn_measured"] = sum(x * f for x, f in s) / sum(x * x for x, _ in s)   # least squares through 0
    return out


def bars(cfg, mat, mp, vals, ip2, law):
    R = mp.radius
    ns, nl, v = int(cfg["n_short"]), int(cfg["n_long"]), float(cfg.get("v", 0.1))
    gap, d0 = 0.1 * R, 2 * R * (1 - 1e-7)     # a hair of overlap, so that every neighbour pair is found
    xs = [d0 * i for i in range(ns)] + [d0 * (ns + i) + gap for i in range(nl)]
    O.bodies.append([utils.sphere((x, 0, 0), R, material=mat) for x in xs])
    for b in O.bodies:
        b.state.blockedDOFs = "yzXYZ"
    O.dt = 0.0
    ip2.setCohesionNow = True
    O.step()                                 # bond each bar (the gap keeps the bars apart)
    ip2.setCohesionNow = False
    for i in O.interactions:
        i.phys.unp = i.geom.penetrationDepth
        i.phys.normalForce = (0, 0, 0)
    cross = O.interactions.has(ns - 1, ns) and O.interactions[ns - 1, ns].isReal
    contacts.soften(O, mp, vals)
    m = O.bodies[0].state.mass
    O.dt = 0.02 * math.sqrt(m / mp.kn)
    c1 = 2 * R * math.sqrt(mp.kn / m)
    for k in range(ns):
        O.bodies[k].state.vel = (v, 0, 0)
    t_end = float(cfg.get("traversals", 3.0)) * 2 * R * nl / c1 + gap / v
    peak, peak_comp = 0.0, 0.0
    ids = list(range(ns, ns + nl))
    while O.time < t_end:
        O.step()
        x = [O.bodies[k].state.pos[0] for k in ids]
        for j in range(nl - 1):
            e = (x[j + 1] - x[j] - d0) / d0
            peak = max(peak, e)
            peak_comp = min(peak_comp, e)
    bonds = sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken and min(i.id1, i.id2) >= ns)
    return {"mode": "bars", "n_short": ns, "n_long": nl, "v": v, "c1": c1, "peak_tension": peak,
            "peak_compression": -peak_comp, "contact_stiffness": vals["contact_stiffness"],
            "bonded_across": bool(cross), "bonds_in_long": bonds, "dt": O.dt}


print(json.dumps([run(c) for c in json.loads(sys.argv[1])]))
