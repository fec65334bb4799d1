"""Slope runs (paper Figs. 5-7): classify a run's trace, final fragment spectrum.

No YADE: pure functions on arrays and on saved run folders.

A run is *surging* while its trace exceeds ``threshold``.  The slope scene's class comes from
the *slide ratio* of its largest intact piece (the block, not its debris),
r(t) = v_L(t) / (g sin(tilt) t), v_L that piece's downslope centre-of-mass speed: 1 for a block
sliding freely from rest, against SLIDE_RATIO = 0.1 (:func:`classify_slide`).  On the
frictionless bed a calved front keeps accelerating, so the total kinetic energy, or the mass
fraction faster than ``surge_speed`` (the former measure, MOBILE_THRESHOLD = 0.25, kept as
``classification_mobile``), count debris and a block creeping just past the speed threshold as
surging.  A block that breaks up entirely (its largest piece under DISINTEGRATED_FRACTION of it)
is ``disintegrated``: a fourth class, with no block left to measure.  Any trace and level work
in :func:`classify_run`:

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
# sliding: the largest piece moves at more than a tenth of free sliding.  Measured with the calibrated
# damping D = 0.1 (report/surge_study.md, 28 runs): every threshold in [0.042, 0.18] gives the same classes
SLIDE_RATIO = 0.1
# disintegrated: the largest intact piece ends with less than a tenth of the block's particles.  Measured with the
# C'-derived damping (runs/slope): surging blocks keep 49 % (f = 0), ground ones under 1 % (f = 0.1)
DISINTEGRATED_FRACTION = 0.1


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


def slide_ratio(t, v_largest, g_par):
    """r = v_L / (g_par t) for t > 0 (g_par = g sin(tilt) [m/s^2]); returns (t, r) without t <= 0."""
    t = np.asarray(t, float)
    v = np.asarray(v_largest, float)
    if t.shape != v.shape or not g_par > 0:
        raise ValueError("t and v_largest must have one shape, and g_par must be > 0")
    k = t > 0
    return t[k], v[k] / (g_par * t[k])


def disintegration_time(t, n_largest, n):
    """The first time the largest intact piece (``n_largest`` particles per record at times ``t``) is
    below DISINTEGRATED_FRACTION of the block's ``n``, if it ends there (the block disintegrated);
    else None."""
    nl = np.asarray(n_largest, float)
    cut = DISINTEGRATED_FRACTION * n
    return float(np.asarray(t, float)[np.argmax(nl < cut)]) if nl[-1] < cut else None


def classify_slide(t, v_largest, g_par, ratio=SLIDE_RATIO, n_largest=None, n=None):
    """The class of a run from its largest piece's downslope speed (see the module docstring):
    :func:`classify_run` on the slide ratio against ``ratio``, with the ratio at the end.  Given the
    largest piece's size ``n_largest`` (per record) and the block's ``n`` particles, a run whose largest
    piece ends below DISINTEGRATED_FRACTION of the block is ``disintegrated`` (no block is left to
    slide or stay put: its mass flows as debris), ``t_switch`` the first record below it."""
    tt, r = slide_ratio(t, v_largest, g_par)
    out = classify_run(tt, r, ratio)
    out["r_final"] = float(r[-1])
    out["r_max_after_first_fifth"] = float(r[tt >= tt[0] + 0.2 * (tt[-1] - tt[0])].max())
    if n_largest is not None:
        nl = np.asarray(n_largest, float)[np.asarray(t, float) > 0]
        if nl.shape != tt.shape or not n > 0:
            raise ValueError("n_largest must have one entry per record, and n must be > 0")
        out["largest_fraction_final"] = float(nl[-1] / n)
        t_dis = disintegration_time(tt, nl, n)
        if t_dis is not None:
            out.update({"class": "disintegrated", "t_switch": t_dis})
    return out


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
