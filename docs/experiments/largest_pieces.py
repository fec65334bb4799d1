"""How much of a calving run's berg mass is one slab: at the snapshots nearest 1, 5 and 20 s, the shares of the
block held by the second- and third-largest pieces, the bergs (pieces of >= 10 particles besides the largest) and
those bergs without the second-largest piece.

    /usr/bin/python3 docs/experiments/largest_pieces.py RUN [RUN ...]

RUN are complete output folders of yade_scripts/calving.py.  Shares are of the particles of the run's block
(analysis/fragments.fragments_of on the snapshot's bonds).  Imports no YADE.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from analysis import calving_outcome as co, fragments  # noqa: E402
from analysis.run_folder import RunFolder  # noqa: E402

TIMES = (1.0, 5.0, 20.0)   # s: the first crack's aftermath, the early stage, the end
BERG_MIN = co.THRESHOLDS["berg_min"]   # particles: the outcome classes' berg


def shares(counts):
    c = np.sort(np.asarray(counts))[::-1]
    n = c.sum()
    c = np.concatenate([c, [0, 0]])
    bergs = c[1:][c[1:] >= BERG_MIN]
    return c[1] / n, c[2] / n, len(bergs), bergs.sum() / n, (bergs.sum() - (c[1] if c[1] >= BERG_MIN else 0)) / n


def main(argv):
    if not argv:
        print("usage: largest_pieces.py RUN [RUN ...]", file=sys.stderr)
        return 2
    print("| run | t (s) | 2nd largest | 3rd largest | bergs (mass) | bergs without the 2nd |")
    print("|---|---|---|---|---|---|")
    for d in argv:
        r = RunFolder(d).require_complete()
        times = np.array([r.snapshot_time(k) for k in range(len(r))])
        for t in TIMES:
            k = int(np.argmin(np.abs(times - t)))
            second, third, nb, mb, rest = shares(fragments.fragments_of(r.snapshot(k)).counts)
            print(f"| {os.path.basename(os.path.normpath(d))} | {times[k]:.3g} | {second:.0%} | {third:.0%} | "
                  f"{nb} ({mb:.0%}) | {rest:.0%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
