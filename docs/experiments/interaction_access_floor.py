"""The floor of a Python creep pass: what reading YADE's interactions, and the bodies, from Python
costs per bond, and what writing a bond costs.

    /usr/bin/python3 docs/experiments/interaction_access_floor.py [Lx=30] [Lz=30]

Builds and bonds a 2D block as the scenes do, then times loops over O.interactions that read
nothing, one attribute, and what the read pass reads (creep_read=yade, engines/yade/creep.py); the
same fields through physics objects cached in a list; what the kinematic pass reads instead (the
bodies' positions in bulk, their orientations through cached State objects); and one write of a
rest overlap or a refreeze flag, each repeated and reported as the median microseconds per bond.
YADE 2023.02a from Debian offers no bulk accessor of per-interaction state (yade._utils has
per-body and global sums only), so a pass that reads its bonds cannot cost less per bond than
iterating them and reading its fields; the kinematic pass reads bodies (three bonds each in 2D) and
touches YADE per bond only where it writes.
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

    ints = [i for i in O.interactions if i.isReal and not i.phys.cohesionBroken]
    phs, gs = [i.phys for i in ints], [i.geom for i in ints]
    states = [O.bodies[b].state for b in range(setup.packing.n)]

    def cached_one_float():
        for p in phs:
            p.unp

    def cached_fields():        # the read pass's per-bond fields through cached objects
        for p, g in zip(phs, gs):
            g.penetrationDepth, p.unp, p.shearForce.squaredNorm(), p.moment_bending.squaredNorm()

    def bodies_bulk_positions():
        block.particle_positions(setup.packing.n)

    def bodies_orientations():  # the kinematic pass's per-body read
        for st in states:
            o = st.ori
            o[1], o[3]

    def write_unp():
        for p in phs:
            p.unp = 1e-6

    def write_shear_tuple():    # a shear force reset from a tuple (converted at every write)
        z = (0.0, 0.0, 0.0)
        for p in phs:
            p.shearForce = z

    from yade import Vector3

    def write_refreeze():       # relax: shear force reset (a Vector3) and the refreeze flag
        z = Vector3(0.0, 0.0, 0.0)
        for p in phs:
            p.shearForce = z
            p.initCohesion = False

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
                    ("one Vector3 squaredNorm", loop_vector_norm), ("the read pass's fields", loop_creep_fields),
                    ("cached physics objects: one float", cached_one_float),
                    ("cached objects: the read pass's four force fields", cached_fields),
                    ("bodies: positions in bulk (coordsAndDisplacements)", bodies_bulk_positions),
                    ("bodies: orientations through cached State objects", bodies_orientations),
                    ("write one rest overlap (cached object)", write_unp),
                    ("write a shear reset from a tuple (cached object)", write_shear_tuple),
                    ("write a shear reset (Vector3) and a flag (cached object)", write_refreeze)):
        ts = []
        for _ in range(7):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        print(f"| {name} | {1e6 * statistics.median(ts) / nb:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
