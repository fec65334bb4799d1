"""When the calving runs make their small pieces: for each run folder given, at every snapshot, the bonds
broken since the first snapshot and the pieces besides the largest, counted as singles, pieces of 2-7
particles and pieces of 8 or more (analysis/fragments.fragments_of).

    /usr/bin/python3 docs/experiments/calving_piece_classes.py RUN [RUN ...]

e.g. runs/calving_overhang/Dcp_L60_drop15_e2e-4_seed* (make calving-overhang).  Measured 2026-12-24 on the
60 m overhang cell at 2e-4 (docs/notebook.md): from 10 s to 20 s the pieces of 8 or more stay at 3-11 a run at
a = 1 m while singles and pieces of 2-7 keep growing, so the late spectrum steepens by attrition and late
secondary break-ups, not by new bergs.
"""
import os
import sys

import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from analysis import fragments, powerlaw_fit  # noqa: E402
from analysis.run_folder import read_snapshot  # noqa: E402


def classes(run):
    """[(t, bonds broken, singles, pieces 2-7, pieces >= 8)] per snapshot of ``run``, the largest piece (by mass)
    left out as the pages' fits leave it out (powerlaw_fit.fit_sample)."""
    snap = os.path.join(run, "snapshots")
    idx = pd.read_csv(os.path.join(snap, "snapshots.csv"))
    out, nb0 = [], None
    for _, row in idx.iterrows():
        sn = read_snapshot(os.path.join(snap, row["particles"]), os.path.join(snap, row["bonds"]))
        fr = fragments.fragments_of(sn)
        c = powerlaw_fit.fit_sample(fr.counts, fr.masses, s_min=1)
        nb = len(sn.bonds)
        nb0 = nb if nb0 is None else nb0
        out.append((float(row["t"]), nb0 - nb, int((c == 1).sum()), int(((c >= 2) & (c < 8)).sum()), int((c >= 8).sum())))
    return out


def main(runs):
    if not runs:
        sys.exit("usage: calving_piece_classes.py RUN [RUN ...]")
    for r in runs:
        cols = [f"t {t:g}: broken {b}, singles {s1}, 2-7 {s2}, 8+ {s8}" for t, b, s1, s2, s8 in classes(r)]
        print(f"{os.path.basename(os.path.normpath(r))}: " + " | ".join(cols))


if __name__ == "__main__":
    main(sys.argv[1:])
