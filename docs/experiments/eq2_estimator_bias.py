"""Is the fitted exponent of the calving spectra an artefact of the estimator?  Draws samples of the
sizes the calving pages fit (20, 50 and 150 pieces of s >= 2, from Eq. 2 with the paper's tau = 1.5
and s0 = 300, 1000 or infinite; analysis/powerlaw_fit.sample_eq2), fits each freely
(powerlaw_fit.fit_eq2, s_min = 2) and prints the mean and median fitted tau, its spread, the mean
standard error the fit reports, and how often the true 1.5 lies within one standard error.

    /usr/bin/python3 docs/experiments/eq2_estimator_bias.py [repeats=300]

Measured (2026-12-24, 300 repeats): the mean fitted tau is 1.33-1.40 at 20 pieces, 1.44-1.47 at 50 and
1.48-1.49 at 150: the estimator is biased low, never high, and its standard errors match the spread
(one-sigma coverage 0.63-0.70).  So the calving cells' 1.8 is not the fit's bias.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from analysis import powerlaw_fit as pf  # noqa: E402


def main(argv):
    repeats = int(dict(a.split("=", 1) for a in argv).get("repeats", 300))
    rng = np.random.default_rng(1)
    for s0 in (300.0, 1000.0, np.inf):
        for n in (20, 50, 150):
            taus, errs, cover = [], [], 0
            for _ in range(repeats):
                s = pf.sample_eq2(1.5, s0, n, s_min=2, rng=rng)
                try:
                    f = pf.fit_eq2(s, s_min=2)
                except (ValueError, RuntimeError, FloatingPointError):
                    continue
                taus.append(f.tau)
                errs.append(f.tau_err)
                cover += abs(f.tau - 1.5) <= f.tau_err
            t = np.array(taus)
            print(f"s0 {s0:g}, {n} pieces: mean tau {t.mean():.3f}, median {np.median(t):.3f}, sd {t.std():.3f}, "
                  f"mean error {np.mean(errs):.3f}, one-sigma coverage {cover / len(t):.2f} ({len(t)} fits)")


if __name__ == "__main__":
    main(sys.argv[1:])
