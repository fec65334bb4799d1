"""Two bonded 2D ice blocks in YADE: one hits the other, at rest, head-on; how many bonds break.

Run by tests/test_impact.py as ``/usr/bin/python3 tests/impact_blocks.py JSON`` with JSON a list of
cases, each an object of keys:

``v``                  the moving block's speed [m/s]
``contact_stiffness``  engines/yade/contacts.soften's ratio after bonding (default 1)
``short``              the moving block's (Lx, Lz) [m] (default (10, 10))
``long``               the struck block's (Lx, Lz) [m] (default (30, 10))
``eps_c``              bond fracture strain (default 1e-4, calving's)
``shear_strength_ratio`` (default 0.35, the calving cells of report/calving_changes.md)
``local_damping``      NewtonIntegrator's damping D (default 0)
``dashpot``            C' [N s/m] of engines/yade/dashpot.py's contact dashpot (default 0: none)
``dashpot_mode``       ``normal`` or ``full`` (default normal)

Both blocks are built and bonded by engines/yade/block.py (``build``, ``bond``) from
engines/model/lattice.build_packing at a = 1 m, E = 1e9 Pa, rho = 917 kg/m^3, the parameters'
defaults otherwise; no floor, no gravity, no damping unless asked; a gap of a/10 keeps the blocks' bonds
apart.  The run lasts ``traversals`` (default 3) times the struck block's length over the 2D
P-wave speed c = sqrt(E / (rho (1 - nu^2))) (the lattice's nu), long enough for the pulse to reach
the far face and come back as tension.  Prints one JSON line: per case, the bonds broken in each
block, the bonds each had, and c.
"""
import dataclasses
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env as yade_env  # noqa: E402

yade_env.load(1)
from yade import O  # noqa: E402

from engines.model import lattice, material  # noqa: E402
from engines.run import params  # noqa: E402
from engines.yade import block, contacts  # noqa: E402

E, RHO, A = 1e9, 917.0, 1.0


def packing_of_two(short, long_, a):
    """The two blocks as one packing, the short one on the left, a/10 apart; returns it and the
    number of particles in the short block."""
    p1 = lattice.build_packing((short[0], a, short[1]), a, 2)
    # the faces' centres stand out by a/2 on alternate rows, in both blocks alike: the struck
    # block's lower corner at the moving one's largest x plus the gap puts every facing pair 1.1 a apart
    x0 = p1.pos[:, 0].max() + 0.1 * a
    p2 = lattice.build_packing((long_[0], a, long_[1]), a, 2, origin=(x0, 0.0, 0.0))
    p = dataclasses.replace(p1, pos=np.concatenate([p1.pos, p2.pos]), bonds=np.concatenate([p1.bonds, p2.bonds + p1.n]),
                            rest_length=np.concatenate([p1.rest_length, p2.rest_length]))
    return p, p1.n


def run(cfg):
    O.reset()
    vals = {k: par.default for k, par in params.REGISTRY.items()}
    vals.update(floor="none", g=0.0, tilt=0.0, eps_c=float(cfg.get("eps_c", 1e-4)),
                shear_strength_ratio=float(cfg.get("shear_strength_ratio", 0.35)),
                contact_stiffness=float(cfg.get("contact_stiffness", 1.0)))
    micro = material.micro_params(E, RHO, A, vals["eps_c"], 2, vals["shear_ratio"], vals["alpha_kr"],
                                  vals["shear_strength_ratio"])
    p, n1 = packing_of_two(cfg.get("short", (10.0, 10.0)), cfg.get("long", (30.0, 10.0)), A)
    scene = block.build(O, p, micro, vals, float(cfg.get("local_damping", 0.0)))
    O.dt = 0.2 * math.sqrt(micro.mass / micro.kn)
    bonds0 = block.bond(O, scene, p)
    contacts.soften(O, micro, vals)
    if float(cfg.get("dashpot", 0.0)) > 0:
        global DASHPOT                           # PyRunner commands run in this module's namespace
        from types import SimpleNamespace
        from yade.wrapper import PyRunner
        from engines.yade.dashpot import Dashpot
        read = lambda: block.particle_positions(p.n)  # noqa: E731
        sim = SimpleNamespace(O=O, runner=SimpleNamespace(positions=read, step_positions=read),
                              setup=SimpleNamespace(packing=p))
        DASHPOT = Dashpot(sim, float(cfg["dashpot"]), full=cfg.get("dashpot_mode", "normal") == "full")
        DASHPOT._pairs()
        DASHPOT.x_prev = block.particle_positions(p.n)
        O.engines = O.engines[:3] + [PyRunner(command="DASHPOT.step()", iterPeriod=1)] + O.engines[3:]
    for k in range(n1):
        O.bodies[k].state.vel = (float(cfg["v"]), 0.0, 0.0)
    nu = micro.lattice_poisson["nu_xz"]
    c = math.sqrt(E / (RHO * (1.0 - nu * nu)))
    length = p.pos[n1:, 0].max() - p.pos[n1:, 0].min() + A
    O.run(int(math.ceil((float(cfg.get("traversals", 3.0)) * length / c + 0.1 * A / float(cfg["v"])) / O.dt)), True)

    def intact(lo, hi):
        return sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken
                   and lo <= i.id1 < hi and lo <= i.id2 < hi)
    b1 = sum(1 for a, b in p.bonds.tolist() if b < n1)
    b2 = len(p.bonds) - b1
    return {"v": float(cfg["v"]), "contact_stiffness": vals["contact_stiffness"], "c": c, "nu": nu,
            "eps_c": vals["eps_c"], "bonds": [b1, b2], "bonds_bonded": bonds0,
            "broken": [b1 - intact(0, n1), b2 - intact(n1, p.n)], "particles": [n1, p.n - n1]}


print(json.dumps([run(c) for c in json.loads(sys.argv[1])]))
