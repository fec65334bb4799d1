"""What a timeseries record's bond scan costs against YADE's own aggregate functions (issue 18).

    /usr/bin/python3 docs/experiments/record_aggregates.py [Lx=30] [Lz=30] [key=value ...]

Builds and bonds a 2D block as the scenes do (porosity 0.01, seed 1), steps it 200 steps, then times,
each as the median of 20 repeats: the full record scan (engines/yade/block.py ``interaction_rows``: one
Python pass over the interactions reading ids, penetration depth, ``unp`` and ``cohesionBroken``, what a
record does where an engine may bond pairs or move rest offsets); the check of the followed bonds
(``FollowedBonds.intact``: each bond's ``iterMadeReal`` and its held phys's ``cohesionBroken``, what a
record does elsewhere, engines/run/runner.py ``bond_scan``); ``O.interactions.countReal()``;
``utils.maxOverlapRatio()``; ``utils.kineticEnergy()``.  It prints the cost per interaction or bond and
compares the largest overlap / radius of the scan (penetration depth less the bond's rest offset ``unp``,
over the pair's smaller radius) with maxOverlapRatio's (penetration depth over the pair's harmonic radius
2 r1 r2 / (r1 + r2), the radius itself on equal spheres, no ``unp``): they agree to within the largest rest
offset, as on the regular lattice.  YADE 2023.02a has no aggregate for the intact bonds or their pairs,
which the record needs for its bond count and fragments.
"""
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from engines.run import params as P  # noqa: E402
from engines.run.setup import Setup  # noqa: E402
from engines.yade import block, env  # noqa: E402
from engines.yade.block import FollowedBonds, interaction_rows  # noqa: E402


def median_time(f, k=20):
    ts, r = [], None
    for _ in range(k):
        w = time.perf_counter()
        r = f()
        ts.append(time.perf_counter() - w)
    return statistics.median(ts), r


def main(argv):
    table = P.select(P.RUN + P.BLOCK + P.ICE + P.ENV)
    try:
        given = {w.partition("=")[0] for w in argv}
        vals, _ = P.parse(table, [w for w in ("Lx=30", "Lz=30") if w.partition("=")[0] not in given] + list(argv))
        setup = Setup(vals)
    except P.ParamError as e:
        P.fail(e)
    env.load(1)
    from yade import O, utils
    O.reset()
    O.dt = setup.dt
    h = block.build(O, setup.packing, setup.micro, vals, setup.damping)
    block.bond(O, h, setup.packing, 0.01, 1)
    O.run(200, True)

    t_scan, rows = median_time(lambda: interaction_rows(O))
    n = len(rows)
    followed = FollowedBonds(O, setup.packing.n)
    t_follow, intact = median_time(followed.intact)
    t_count, count = median_time(lambda: O.interactions.countReal())
    t_over, over = median_time(lambda: utils.maxOverlapRatio())
    t_ek, _ = median_time(lambda: utils.kineticEnergy())
    ratio = np.array([r[2] for r in rows]) / setup.micro.radius
    print(f"{setup.packing.n} particles, {n} real interactions ({count} by countReal), "
          f"{sum(1 for r in rows if not r[3])} intact bonds")
    print(f"record scan {t_scan / n * 1e6:.2f} us per interaction ({t_scan * 1e3:.2f} ms); "
          f"followed bonds' check {t_follow / len(intact) * 1e6:.2f} us per bond ({t_follow * 1e3:.2f} ms); "
          f"countReal {t_count * 1e6:.1f} us; maxOverlapRatio {t_over / n * 1e6:.3f} us per interaction "
          f"({t_over * 1e3:.3f} ms); kineticEnergy {t_ek * 1e3:.3f} ms")
    print(f"largest overlap / radius: scan {max(0.0, float(ratio.max())):.4e}, maxOverlapRatio {over:.4e}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
