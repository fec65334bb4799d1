"""The floor of a Python creep pass: what reading YADE's interactions from Python costs per bond.

    /usr/bin/python3 docs/experiments/interaction_access_floor.py [Lx=30] [Lz=30]

Builds and bonds a 2D block as the scenes do, then times loops over O.interactions that read
nothing, one attribute, and what the creep pass reads (engines/yade/creep.py), each repeated and
reported as the median microseconds per bond.  A Python pass cannot cost less per bond than
iterating the interactions and reading the fields it needs; YADE 2023.02a from Debian offers no
bulk accessor of per-interaction state (yade._utils has per-body and global sums only).
"""
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from engines.run import params as P  # noqa: E402
from engines.run.setup import Setup  # noqa: E402
from engines.yade import block, env  # noqa: E402


def main(argv):
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV)
    vals, _ = P.parse(table, ["Lx=30", "Lz=30", *argv])
    setup = Setup(vals)
    env.load(1)
    from yade import O
    O.reset()
    O.dt = setup.dt
    h = block.build(O, setup.packing, setup.micro, vals, setup.damping)
    block.bond(O, h, setup.packing)
    O.run(50, True)
    nb = sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken)

    def loop_nothing():
        for i in O.interactions:
            pass

    def loop_isreal():
        for i in O.interactions:
            i.isReal

    def loop_one_float():
        for i in O.interactions:
            i.phys.unp

    def loop_vector_norm():
        for i in O.interactions:
            i.phys.normalForce.squaredNorm()

    def loop_creep_fields():       # what Creep.step reads of an intact bond (pass mode, melting on)
        out = []
        for i in O.interactions:
            if not i.isReal or i.id1 >= 10 ** 9:
                continue
            ph = i.phys
            if ph.cohesionBroken:
                continue
            out.append((i.geom.penetrationDepth, ph.unp, ph.shearForce.squaredNorm(), ph.normalAdhesion,
                        ph.shearAdhesion, ph.tangensOfFrictionAngle, ph.normalForce.squaredNorm(),
                        ph.moment_bending.squaredNorm(), ph.moment_twist.squaredNorm()))

    def all_list():
        for i in O.interactions.all():
            pass

    import yade._utils as yu
    print(f"{setup.packing.n} particles, {nb} bonds, {O.interactions.countReal()} real interactions")
    # what YADE offers besides iterating: the container's methods and the C++ helpers of yade._utils
    # (per-body or global sums: none returns per-interaction forces, moments or rest overlaps)
    print("O.interactions:", ", ".join(n for n in dir(O.interactions) if not n.startswith("_")))
    print("yade._utils:", ", ".join(n for n in dir(yu) if not n.startswith("_")))
    print("| loop over O.interactions | µs per bond (median of 7) |")
    print("|---|---|")
    for name, f in (("iterate only", loop_nothing), ("O.interactions.all()", all_list),
                    ("read isReal", loop_isreal), ("read one float (phys.unp)", loop_one_float),
                    ("one Vector3 squaredNorm", loop_vector_norm), ("the creep pass's fields", loop_creep_fields)):
        ts = []
        for _ in range(7):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        print(f"| {name} | {1e6 * statistics.median(ts) / nb:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
