"""Eq. 2's free exponent of a calving cell, pooled over its seeds, at every snapshot time: when the spectrum
enters the paper's 1.5 +- 0.3, and how the fixed early stage (``early_time``) sits in that history.

    /usr/bin/python3 docs/experiments/spectrum_over_time.py RUN [RUN ...]

RUN are complete output folders of yade_scripts/calving.py with the same snapshot times.  For each snapshot
time: pieces of s >= 2 without each run's largest (analysis/powerlaw_fit.fit_sample), pooled over the runs,
their number, and the free tau (maximum likelihood, Eq. 2) with its error and the likelihood-ratio p of
tau = 1.5; also the bonds broken by then (summed over the runs) as a share of those broken by the end.
Imports no YADE.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from analysis import fragments, powerlaw_fit  # noqa: E402
from analysis.run_folder import RunFolder  # noqa: E402


def main(argv):
    runs = [RunFolder(d).require_complete() for d in argv]
    if not runs:
        print("usage: spectrum_over_time.py RUN [RUN ...]", file=sys.stderr)
        return 2
    times = [runs[0].snapshot_time(k) for k in range(len(runs[0]))]
    broken_end = sum(int(r.timeseries["bonds"].iloc[0] - r.timeseries["bonds"].iloc[-1]) for r in runs)
    print(f"{len(runs)} runs; bonds broken by the end: {broken_end}")
    print("| t (s) | share of the final broken bonds | pieces s ≥ 2 | τ free | s0 | LR p of 1.5 |")
    print("|---|---|---|---|---|---|")
    for k, t in enumerate(times):
        pooled, broken = [], 0
        for r in runs:
            fr = fragments.fragments_of(r.snapshot(r.nearest_snapshot(t)))
            pooled.append(powerlaw_fit.fit_sample(fr.counts, fr.masses))
            ts = r.timeseries
            broken += int(ts["bonds"].iloc[0] - ts["bonds"][ts["t"] <= t + 1e-9].iloc[-1])
        s = np.concatenate(pooled)
        share = broken / broken_end if broken_end else 0.0
        if s.size < 3 or np.unique(s).size < 2:
            print(f"| {t:g} | {share:.0%} | {s.size} | – | – | – |")
            continue
        e = powerlaw_fit.exponent_test(s, 1.5)
        f = e["free"]
        s0 = "∞" if not np.isfinite(f.s0) else f"{f.s0:.3g}"
        print(f"| {t:g} | {share:.0%} | {s.size} | {f.tau:.2f} ± {f.tau_err:.2f} | {s0} | {e['lr']['p_value']:.2g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
