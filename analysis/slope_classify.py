"""Slope runs (paper Figs. 5-7): classify a kinetic-energy trace, final fragment spectrum.

No YADE: pure functions on arrays and on saved run folders.

A run is *surging* while its trace exceeds ``threshold``.  The slope scene classifies
the mobile mass fraction (mass moving faster than ``surge_speed``) against
MOBILE_THRESHOLD = 0.25 (a third of the block below its top anchor) rather than Ekin itself: on the
frictionless bed a calved front keeps accelerating, so its kinetic energy alone
would eventually pass any fixed level; any trace and level work here:

* ``surging``   -- it crosses the threshold within the first ``early`` fraction of
  the run and stays above it to the end;
* ``quiescent`` -- it ends below the threshold (or crossed it only in its last
  ``min_dip`` records) (a front that calves and flows while
  the block stays put; a transient spike that dies out is still quiescent);
* ``switched``  -- it ends above the threshold but crossed it (for the last time)
  after the first ``early`` fraction: quiescent first, then a surge; ``t_switch`` is
  the time of that last upward crossing.

A trace is "above" from the last upward crossing on only if it stays above to the
end; short dips below the threshold of fewer than ``min_dip`` records are ignored.
"""
import numpy as np

# surging: more than a quarter of the mass -- a third of the block below the 50 m top anchor --
# moves faster than surge_speed; a front calved beyond the last anchor patch is < 10 % of the mass
MOBILE_THRESHOLD = 0.25


def classify_run(t, ekin, threshold, early=0.2, min_dip=3):
    """Classify one trace (Ekin, or the mobile mass fraction) against ``threshold``.
    Returns {"class", "t_switch" (s or None), "t_cross_first"}."""
    t = np.asarray(t, float)
    e = np.asarray(ekin, float)
    if t.ndim != 1 or t.shape != e.shape or t.size < 2:
        raise ValueError("t and ekin must be 1-D arrays of the same length >= 2")
    if not threshold > 0:
        raise ValueError("threshold must be > 0")
    above = e > threshold
    # ignore dips shorter than min_dip records
    if min_dip > 1:
        k = 0
        while k < len(above):
            if not above[k]:
                j = k
                while j < len(above) and not above[j]:
                    j += 1
                if k > 0 and j < len(above) and j - k < min_dip:
                    above[k:j] = True
                k = j
            else:
                k += 1
    first = int(np.argmax(above)) if above.any() else None
    t_first = None if first is None else float(t[first])
    below = np.nonzero(~above)[0]
    k = 0 if below.size == 0 else int(below[-1]) + 1     # start of the final run above
    if not above[-1] or len(above) - k < min_dip:      # (a crossing in the last records is not a switch)
        return {"class": "quiescent", "t_switch": None, "t_cross_first": t_first}
    t_up = float(t[k])
    if t_up - t[0] <= early * (t[-1] - t[0]):
        return {"class": "surging", "t_switch": None, "t_cross_first": t_first}
    return {"class": "switched", "t_switch": t_up, "t_cross_first": t_first}


def elastic_mask(n, bonds0, bonds):
    """True for particles whose initial bonds are all intact (elastic), False for
    viscous ones (a bond broken).  ``bonds0``/``bonds``: (k, 2) arrays of indices."""
    d0 = np.bincount(np.asarray(bonds0, int).ravel(), minlength=n)
    d = np.bincount(np.asarray(bonds, int).ravel(), minlength=n)
    return d >= d0


def final_spectrum(run_dir, s_min=1):
    """Fragment sizes of the last snapshot of the run folder ``run_dir`` (complete or still
    running) with a pure power-law fit and a free Eq. 2 fit (analysis/powerlaw_fit.py),
    both leaving out the largest fragment."""
    from analysis import fragments, powerlaw_fit
    from analysis.run_folder import RunFolder
    run = RunFolder(run_dir)
    sizes = np.asarray(fragments.fragments_of(run.snapshot(-1)).counts)
    out = {"t": run.snapshot_time(-1), "fragments": int(len(sizes)), "largest": int(sizes.max()),
           "sizes": sorted(int(x) for x in sizes), "s_min": s_min, "fit_excludes": "the largest fragment"}
    for name, fit in (("power_law", lambda s: powerlaw_fit.fit_power_law(s, s_min=s_min)),
                      ("eq2_free", lambda s: powerlaw_fit.fit_eq2(s, s_min=s_min))):
        try:
            # the largest fragment (the intact block or its main body) is not part of the debris
            f = fit(np.sort(sizes)[:-1] if len(sizes) > 2 else sizes)
            out[name] = {"tau": f.tau, "tau_err": f.tau_err, "s0": f.s0, "n": f.n}
        except (ValueError, RuntimeError, FloatingPointError) as e:
            out[name] = {"error": str(e)}
    return out
