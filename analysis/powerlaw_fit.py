r"""Maximum-likelihood fits of fragment-size distributions.

Model (Eq. 2 of Åström et al. 2013), for *integer* sizes s >= s_min
(fragment sizes in particles, dimensionless):

.. math::  P(s) = s^{-\tau} e^{-s/s_0} / Z(\tau, s_0),
           \qquad Z = \sum_{s=s_{min}}^{\infty} s^{-\tau} e^{-s/s_0}.

The crack-branching-merging theory gives tau = (2D-1)/D (1.5 in 2D, 5/3 in
3D, :func:`theory_exponent`); a grinding process gives a pure power law
(s0 = inf, n(s) ~ s^-2.3 for the surging block of the paper's Fig. 3B).

Numerics.  In the natural parameters (tau, beta = 1/s0) the model is an
exponential family with sufficient statistics (ln s, s), so the negative
log-likelihood  NLL = n [tau <ln s>_data + beta <s>_data + ln Z]  is convex,
its gradient is n (data means - model means) and its Hessian (= observed =
expected Fisher information) is n times the model covariance of (ln s, s).
The fit is a damped Newton iteration on that convex function.  Z and the
model moments are sums over integers: the first ``_N_EXACT`` terms are summed
exactly; the remainder is replaced by the midpoint-rule integral from
s_min + _N_EXACT - 1/2 (relative error ~ tau / (24 N_EXACT^(tau+1)), < 1e-10),
computed with Gauss-Legendre panels in ln s up to where e^{-s/s0} < e^{-60}
(any s0, however large), or analytically when s0 = inf.
Standard errors come from the inverse Fisher information; the error of s0
is propagated from that of beta (delta method, s0_err = beta_err * s0**2).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.stats import chi2

from engines.model import paper

_N_EXACT = 4096            # integers summed exactly, from s_min
_CUT = 60.0                # tail truncated where beta * s > _CUT (+ margin for tau < 0)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_PANELS_PER_DECADE = 2
_S_CAP = 2.0**62           # sample_eq2 clips draws here (int64 range)
FIT_ERRORS = (ValueError, RuntimeError, FloatingPointError, np.linalg.LinAlgError)   # how a fit of a sample fails


def theory_exponent(D) -> float:
    """Crack-branching-merging exponent tau = (2D - 1) / D (1.5 for D=2, 5/3 for D=3): the paper's
    value, engines/model/paper.py."""
    return paper.tau_calving(D)


def _gl_nodes(a: float, b: float):
    """Nodes x and log-weights for  int_a^b g(x) dx  with GL panels in ln x."""
    la, lb = np.log(a), np.log(b)
    n_pan = max(1, int(np.ceil(_PANELS_PER_DECADE * (lb - la) / np.log(10.0))))
    edges = np.linspace(la, lb, n_pan + 1)
    half = 0.5 * np.diff(edges)[:, None]
    t = (0.5 * (edges[:-1] + edges[1:]))[:, None] + half * _GL_X[None, :]
    x = np.exp(t).ravel()
    logw = (np.log(half * _GL_W[None, :]) + t).ravel()   # dx = x dt
    return x, logw


def _nodes(tau: float, beta: float, s_min: int):
    """Nodes x, log-weights logw and start X0 of an analytic tail (beta == 0 only).

    sum_{s >= s_min} g(s) ~= sum_i exp(logw_i) g(x_i)  [+ int_{X0}^inf g for beta == 0].
    """
    extent = np.inf if beta == 0 else (_CUT + 10.0 * max(0.0, -tau)) / beta
    n_ex = int(min(_N_EXACT, np.ceil(extent) + 1))
    x = np.arange(s_min, s_min + n_ex, dtype=float)
    logw = np.zeros(n_ex)
    x0 = s_min + n_ex - 0.5
    if n_ex == _N_EXACT and beta > 0 and x0 < s_min + extent:
        xt, lwt = _gl_nodes(x0, s_min + extent)
        x, logw = np.concatenate([x, xt]), np.concatenate([logw, lwt])
    return x, logw, x0


def _moments(tau: float, beta: float, s_min: int):
    """ln Z, model means of (ln s, s) and their covariance (2x2).

    For beta == 0 (pure power law, needs tau > 1) only the ln s entries are
    computed (the s entries are nan).  Returns ln Z = inf where Z diverges.
    """
    nan2 = np.full((2, 2), np.nan)
    if beta < 0 or (beta == 0 and tau <= 1):
        return np.inf, np.full(2, np.nan), nan2
    x, logw, x0 = _nodes(tau, beta, s_min)
    lx = np.log(x)
    a = logw - tau * lx - beta * x
    amax = a.max()
    e = np.exp(a - amax)
    if beta > 0:
        z = e.sum()
        p = e / z
        m = np.array([p @ lx, p @ x])
        dl, dx = lx - m[0], x - m[1]
        cov = np.array([[p @ (dl * dl), p @ (dl * dx)], [p @ (dl * dx), p @ (dx * dx)]])
        return amax + np.log(z), m, cov
    # beta == 0: analytic tail  int_{x0}^inf x^-tau (ln x)^j dx,  j = 0, 1, 2
    u, L = tau - 1.0, np.log(x0)
    c = np.exp(-u * L - amax)
    t0, t1, t2 = c / u, c * (L / u + 1 / u**2), c * (L * L / u + 2 * L / u**2 + 2 / u**3)
    z = e.sum() + t0
    m1 = (e @ lx + t1) / z
    m2 = (e @ (lx * lx) + t2) / z
    cov = nan2.copy()
    cov[0, 0] = max(m2 - m1 * m1, 0.0)
    return amax + np.log(z), np.array([m1, np.nan]), cov


@dataclass(frozen=True)
class Eq2Fit:
    """Result of a maximum-likelihood fit of Eq. 2 (or of a pure power law).

    tau, tau_err : exponent and its standard error (tau_err = nan if tau was fixed)
    s0, s0_err   : cutoff size (particles) and its standard error; s0 = inf
                   (and s0_err = nan) for a pure power law
    beta, beta_err : 1/s0 and its standard error (1/particles)
    cov          : covariance of the free parameters among (tau, beta)
    loglik       : maximised log-likelihood (natural log)
    n            : number of sizes used (those >= s_min)
    s_min        : smallest size included
    tau_fixed    : True if tau was held fixed
    model        : "eq2" or "power_law"
    converged    : Newton iteration met its tolerance
    """

    tau: float
    tau_err: float
    s0: float
    s0_err: float
    beta: float
    beta_err: float
    loglik: float
    n: int
    s_min: int
    tau_fixed: bool
    model: str
    converged: bool
    cov: np.ndarray = field(repr=False, default=None)

    @property
    def n_params(self) -> int:
        """Number of fitted parameters."""
        return (0 if self.tau_fixed else 1) + (1 if self.model == "eq2" else 0)

    @property
    def aic(self) -> float:
        """Akaike information criterion 2k - 2 ln L."""
        return 2.0 * self.n_params - 2.0 * self.loglik


def _prepare(sizes, s_min):
    s_min = int(s_min)
    if s_min < 1:
        raise ValueError("s_min must be an integer >= 1")
    s = np.asarray(sizes, dtype=float).ravel()
    if not np.all(np.isfinite(s)) or np.any(s != np.round(s)):
        raise ValueError("sizes must be finite integers (fragment sizes in particles)")
    s = s[s >= s_min]
    if s.size < 2 or np.unique(s).size < 2:
        raise ValueError("need at least two distinct sizes >= s_min to fit")
    return s, s_min


def _newton(theta, free, stats, n, s_min, s_max, tol=1e-10, max_iter=300):
    """Minimise NLL over the free entries of theta = [tau, beta] (beta > 0 kept
    interior; beta == 0 with free[1] False means a pure power law).

    Returns theta, converged flag, boundary flag (beta driven to 0).
    """
    theta = np.array(theta, dtype=float)
    idx = np.flatnonzero(free)

    def evaluate(th):
        logz, m, cov = _moments(th[0], th[1], s_min)
        f = n * (th[0] * stats[0] + (th[1] * stats[1] if th[1] > 0 else 0.0) + logz)
        return f, n * (stats - m)[idx], n * cov[np.ix_(idx, idx)]

    f, g, h = evaluate(theta)
    if not np.isfinite(f):
        raise ValueError("starting point has divergent normalisation")
    for _ in range(max_iter):
        try:
            d = -np.linalg.solve(h, g)
        except np.linalg.LinAlgError:
            d = -g / np.maximum(np.abs(np.diag(h)), 1e-300)
        dec = -g @ d                       # Newton decrement squared
        if not np.isfinite(dec) or dec < 0:
            d = -g / np.maximum(np.abs(np.diag(h)), 1e-300)
            dec = -g @ d
        if dec / 2 < tol:
            return theta, True, False
        step = np.zeros(2)
        step[idx] = d
        if free[1] and step[1] < 0 and theta[1] * s_max < 1e-12:
            return theta, True, True       # optimum at beta = 0 (s0 = inf)
        t = 1.0
        if free[1] and step[1] < 0:
            t = min(t, 0.9 * theta[1] / -step[1])
        while t > 1e-14:
            cand = theta + t * step
            fc, gc, hc = evaluate(cand)
            if np.isfinite(fc) and fc <= f - 0.25 * t * dec:
                break
            t *= 0.5
        else:
            return theta, dec / 2 < 1e-6, False   # cannot improve (round-off level)
        theta, f, g, h = cand, fc, gc, hc
    return theta, False, False


def _result(theta, tau_fixed, model, s, s_min, converged):
    n = s.size
    tau, beta = float(theta[0]), float(theta[1])
    logz, m, cov_model = _moments(tau, beta, s_min)
    ll = -n * (tau * np.log(s).mean() + (beta * s.mean() if beta > 0 else 0.0) + logz)
    free = [not tau_fixed, model == "eq2"]
    idx = np.flatnonzero(free)
    if idx.size:
        cov = np.linalg.inv(n * cov_model[np.ix_(idx, idx)])
    else:
        cov = np.empty((0, 0))
    errs = dict(zip(idx, np.sqrt(np.diag(cov))))
    tau_err = float(errs.get(0, np.nan))
    beta_err = float(errs.get(1, np.nan))
    if model == "eq2":
        s0, s0_err = 1.0 / beta, beta_err / beta**2
    else:
        s0, s0_err = np.inf, np.nan
    return Eq2Fit(tau=tau, tau_err=tau_err, s0=s0, s0_err=float(s0_err), beta=beta,
                  beta_err=beta_err, loglik=float(ll), n=int(n), s_min=s_min,
                  tau_fixed=tau_fixed, model=model, converged=bool(converged), cov=cov)


def _tau_guess(s, s_min):
    """Discrete power-law approximation (Clauset et al. 2009), clipped."""
    t = 1.0 + s.size / np.sum(np.log(s / (s_min - 0.5)))
    return float(np.clip(t, 1.05, 4.0))


def fit_power_law(sizes, s_min: int = 1) -> Eq2Fit:
    """ML fit of a pure discrete power law P(s) = s^-tau / zeta(tau, s_min), s >= s_min.

    Returns an :class:`Eq2Fit` with ``model="power_law"``, s0 = inf; the
    exponent is ``tau`` with standard error ``tau_err``.  Use for the
    grinding spectrum (n(s) ~ s^-2.3 in the paper).  Requires tau > 1.
    """
    s, s_min = _prepare(sizes, s_min)
    stats = np.array([np.log(s).mean(), s.mean()])
    theta, conv, _ = _newton([_tau_guess(s, s_min), 0.0], [True, False], stats, s.size,
                             s_min, s.max())
    return _result(theta, False, "power_law", s, s_min, conv)


def fit_eq2(sizes, tau=None, s_min: int = 1) -> Eq2Fit:
    """ML fit of Eq. 2, P(s) ~ s^-tau exp(-s/s0), to integer sizes s >= s_min.

    Parameters
    ----------
    sizes : array_like of int
        Fragment sizes in particles; sizes < s_min are discarded.
    tau : float, optional
        If given, the exponent is held fixed (e.g. ``theory_exponent(2)``) and
        only s0 is fitted; otherwise tau and s0 are both fitted.
    s_min : int
        Smallest size included in the fit (default 1).

    Returns
    -------
    Eq2Fit
        If the likelihood is maximal at s0 = inf (data at least as heavy-tailed
        as a power law, which needs a fitted tau > 2), the pure power-law
        result is returned (``model="power_law"``; with tau fixed, tau must
        then exceed 1).
    """
    s, s_min = _prepare(sizes, s_min)
    tau_fixed = tau is not None
    u = np.unique(s)
    if not tau_fixed and u.size == 2 and u[1] - u[0] == 1:
        # (<ln s>, <s>) on the hull boundary: the likelihood has no maximum
        raise ValueError("free fit needs sizes other than just two consecutive integers")
    stats = np.array([np.log(s).mean(), s.mean()])
    t0 = float(tau) if tau_fixed else _tau_guess(s, s_min)
    theta, conv, boundary = _newton([t0, 1.0 / s.max()], [not tau_fixed, True], stats,
                                    s.size, s_min, s.max())
    if boundary:
        if tau_fixed:
            return _result([t0, 0.0], True, "power_law", s, s_min, True)
        return fit_power_law(s, s_min)
    return _result(theta, tau_fixed, "eq2", s, s_min, conv)


def likelihood_ratio_test(restricted: Eq2Fit, full: Eq2Fit, boundary: bool = False) -> dict:
    """Likelihood-ratio test of a nested pair of fits of the same sample.

    ``restricted`` must be a special case of ``full`` (e.g. Eq. 2 with tau fixed
    at the theory value vs. free Eq. 2; pure power law vs. free Eq. 2).
    Returns ``{"statistic", "dof", "p_value", "delta_aic"}`` with
    statistic = 2 (lnL_full - lnL_restricted), p from chi^2(dof), and
    delta_aic = AIC_full - AIC_restricted (negative favours ``full``).
    Set ``boundary=True`` when the restriction puts a parameter on the edge
    of its range (s0 = inf, i.e. 1/s0 = 0): p is then halved (chi-bar^2
    mixture, Self & Liang 1987).
    """
    if restricted.n != full.n or restricted.s_min != full.s_min:
        raise ValueError("fits must use the same sample and s_min")
    dof = full.n_params - restricted.n_params
    if dof <= 0:
        raise ValueError("full model must have more free parameters than restricted")
    stat = max(0.0, 2.0 * (full.loglik - restricted.loglik))
    p = float(chi2.sf(stat, dof)) * (0.5 if boundary else 1.0)
    return {"statistic": stat, "dof": dof, "p_value": p, "delta_aic": full.aic - restricted.aic}


def sample_eq2(tau: float, s0: float, n: int, s_min: int = 1, rng=None) -> np.ndarray:
    """Draw ``n`` integer sizes from the discrete Eq. 2 distribution on s >= s_min.

    Inverse-CDF sampling over the exact table s_min .. s_min + min(60 s0, 2^20);
    the (tiny or, for very large s0, non-negligible) remaining tail is drawn from
    the continuous density x^-tau e^{-x/s0} on x > s_max_table - 1/2 by rejection
    and rounded to the nearest integer.  ``s0 = np.inf`` gives a pure power law
    (requires tau > 1); finite s0 requires tau >= 0.
    Draws are clipped at 2^62 (int64 range; matters only for s0 = inf, tau near 1).
    ``rng`` is a numpy Generator or a seed.
    """
    rng = np.random.default_rng(rng)
    s_min, n = int(s_min), int(n)
    if s_min < 1 or n < 0:
        raise ValueError("need s_min >= 1 and n >= 0")
    beta = 0.0 if np.isinf(s0) else 1.0 / float(s0)
    if beta < 0 or (beta == 0 and tau <= 1) or (beta > 0 and tau < 0):
        raise ValueError("need s0 > 0 and tau > 1 (s0 = inf) or tau >= 0 (finite s0)")
    n_tab = int(min(2**20, np.ceil(_CUT / beta) + 1 if beta > 0 else 2**20))
    s_tab = np.arange(s_min, s_min + n_tab, dtype=float)
    la = -tau * np.log(s_tab) - beta * s_tab
    amax = la.max()
    w = np.exp(la - amax)
    x0 = s_min + n_tab - 0.5
    if beta > 0 and x0 >= s_min + _CUT / beta:
        tail = 0.0
    elif beta > 0:
        xt, lwt = _gl_nodes(x0, x0 + _CUT / beta)
        tail = np.exp(lwt - tau * np.log(xt) - beta * xt - amax).sum()
    else:
        tail = np.exp(-(tau - 1.0) * np.log(x0) - amax) / (tau - 1.0)
    cdf = np.cumsum(w)
    total = cdf[-1] + tail
    u = rng.random(n) * total
    out = np.empty(n)
    in_tab = u < cdf[-1]
    out[in_tab] = s_tab[np.minimum(np.searchsorted(cdf, u[in_tab], side="right"), n_tab - 1)]
    n_tail = int((~in_tab).sum())
    draws = []
    while n_tail > 0:
        m = max(64, 2 * n_tail)
        if tau > 1:        # Pareto proposal, accept with e^{-beta (x - x0)}
            x = x0 * rng.random(m) ** (-1.0 / (tau - 1.0))
            acc = rng.random(m) < np.exp(-beta * (x - x0))
        else:              # exponential proposal, accept with (x / x0)^-tau
            x = x0 + rng.exponential(1.0 / beta, m)
            acc = rng.random(m) < (x / x0) ** (-tau)
        x = x[acc][:n_tail]
        draws.append(x)
        n_tail -= x.size
    if draws:
        x = np.minimum(np.round(np.concatenate(draws)), _S_CAP)
        out[~in_tab] = np.maximum(x, s_min + n_tab)
    return out.astype(np.int64)


@dataclass(frozen=True)
class SpectrumFit:
    """The project's fit convention for one fragment spectrum (:func:`fit_spectrum`).

    pieces, particles : number of pieces and of particles in the spectrum
    largest, largest_frac : the largest piece (particles) and its share of the particles
    singles, singles_frac : the single particles and their share of the particles
    s_min : smallest size fitted; the fitted sample is every piece >= s_min but the largest
    n, decades : fragments fitted and the decades they span, log10(max / s_min)
    tau0 : the exponent tested (theory: (2D - 1) / D)
    free, fixed : Eq. 2 fitted freely and with tau = tau0 (None, with ``error``, when the sample
                  cannot be fitted)
    lr_statistic, lr_p : likelihood-ratio test of tau = tau0 against the free fit (chi^2, 1 dof:
                         both maximise over s0 >= 0, the free fit over tau too)
    """

    pieces: int
    particles: int
    largest: int
    largest_frac: float
    singles: int
    singles_frac: float
    s_min: int
    n: int
    decades: float
    tau0: float
    free: Eq2Fit = None
    fixed: Eq2Fit = None
    lr_statistic: float = float("nan")
    lr_p: float = float("nan")
    error: str = ""

    def text(self) -> str:
        """One line: singles and largest apart, the fit, its sample and the test."""
        head = (f"{self.pieces} pieces: largest {self.largest} ({100 * self.largest_frac:.0f} %), "
                f"singles {100 * self.singles_frac:.0f} %; fit s >= {self.s_min} without the largest: "
                f"n = {self.n} over {self.decades:.1f} decades")
        if self.free is None:
            return f"{head}; no fit ({self.error})"
        s0 = "∞" if not np.isfinite(self.free.s0) else f"{self.free.s0:.3g}"
        return (f"{head}; free τ = {self.free.tau:.2f} ± {self.free.tau_err:.2f}, s0 = {s0}; "
                f"τ = {self.tau0:.2f}: LR {self.lr_statistic:.2f}, p = {self.lr_p:.2g}")


def fit_sample(counts, masses=None, s_min: int = 2) -> np.ndarray:
    """The sizes a spectrum is fitted over: ``counts`` (particles per piece) without the largest piece
    (by ``masses`` if given, else by count; the first of equal ones) and without sizes below s_min."""
    c = np.asarray(counts, dtype=np.int64)
    if c.size == 0:
        return c
    k = int(np.argmax(np.asarray(masses, float) if masses is not None else c))
    rest = np.delete(c, k)
    return rest[rest >= s_min]


def as_eq2(fit: Eq2Fit) -> Eq2Fit:
    """The fit as a member of the Eq. 2 family: a power-law result (the likelihood's maximum at
    s0 = inf, i.e. 1/s0 = 0, the family's boundary) is relabelled ``model="eq2"`` so that it counts
    its 1/s0 as a fitted parameter; an Eq. 2 result is returned unchanged."""
    return fit if fit.model == "eq2" else replace(fit, model="eq2")


def exponent_test(sample, tau0, s_min: int = 2) -> dict:
    """Eq. 2 fitted to ``sample`` (sizes >= s_min) freely and with tau = tau0, and the
    likelihood-ratio test of tau = tau0 (:func:`likelihood_ratio_test`, 1 dof: a fit whose optimum
    is at s0 = inf enters as the Eq. 2 fit on that boundary, :func:`as_eq2`).  Returns a dict with
    free, fixed (Eq2Fit) and lr (statistic, dof, p_value, delta_aic)."""
    free = fit_eq2(sample, s_min=s_min)
    fixed = fit_eq2(sample, tau=tau0, s_min=s_min)
    return {"free": free, "fixed": fixed, "lr": likelihood_ratio_test(as_eq2(fixed), as_eq2(free))}


def fit_spectrum(counts, tau0, s_min: int = 2) -> SpectrumFit:
    """Fit a fragment spectrum (sizes in particles, one per piece) the project's way: the single
    particles and the largest piece reported apart, Eq. 2 fitted by maximum likelihood to the
    pieces of s >= ``s_min`` without the largest (:func:`fit_sample`), freely and with tau = ``tau0``,
    and the likelihood-ratio test of tau = tau0 (:func:`exponent_test`)."""
    c = np.asarray(counts, dtype=np.int64)
    if c.size == 0:
        raise ValueError("empty spectrum")
    total, largest = int(c.sum()), int(c.max())
    sample = fit_sample(c, s_min=s_min)
    dec = float(np.log10(sample.max() / s_min)) if sample.size else 0.0
    base = dict(pieces=int(c.size), particles=total, largest=largest, largest_frac=largest / total,
                singles=int((c == 1).sum()), singles_frac=float((c == 1).sum()) / total, s_min=int(s_min),
                n=int(sample.size), decades=dec, tau0=float(tau0))
    try:
        if sample.size < 3:
            raise ValueError(f"{sample.size} pieces to fit")
        t = exponent_test(sample, tau0, s_min)
    except (ValueError, RuntimeError, FloatingPointError) as e:
        return SpectrumFit(**base, error=str(e))
    return SpectrumFit(**base, free=t["free"], fixed=t["fixed"], lr_statistic=t["lr"]["statistic"],
                       lr_p=t["lr"]["p_value"])


def range_test(sample, s_hi: int, s_lo: int = 2, n_boot: int = 100, rng=1) -> dict:
    """Whether one Eq. 2 describes ``sample`` (sizes >= s_lo) over its whole range: tau fitted freely over
    s >= s_lo and over s >= s_hi only, their difference ``drop`` = tau_lo - tau_hi, and a parametric
    bootstrap of that difference under the Eq. 2 fitted over s >= s_lo (``n_boot`` samples of the same
    size drawn with :func:`sample_eq2`, each fitted both ways).  ``p`` is the fraction of bootstrap
    differences at least as far from zero as the observed one (two-sided): a small p says the small
    pieces (s_lo <= s < s_hi) follow another law than the large ones.  Bootstrap samples that cannot be
    fitted are left out (``n_boot`` counts those used).  Raises ValueError when either range has fewer
    than 3 pieces."""
    s = np.asarray(sample, dtype=np.int64)
    s = s[s >= s_lo]
    hi = s[s >= s_hi]
    if s.size < 3 or hi.size < 3:
        raise ValueError(f"{s.size} pieces of s >= {s_lo}, {hi.size} of s >= {s_hi}")
    low, high = fit_eq2(s, s_min=s_lo), fit_eq2(hi, s_min=s_hi)
    drop = low.tau - high.tau
    gen = np.random.default_rng(rng)
    boot = []
    for _ in range(int(n_boot)):
        b = sample_eq2(low.tau, low.s0, s.size, s_min=s_lo, rng=gen)
        bh = b[b >= s_hi]
        if bh.size < 3:
            continue
        try:
            boot.append(fit_eq2(b, s_min=s_lo).tau - fit_eq2(bh, s_min=s_hi).tau)
        except FIT_ERRORS:
            continue
    boot = np.asarray(boot)
    p = float((np.abs(boot) >= abs(drop)).sum() + 1) / (boot.size + 1) if boot.size else float("nan")
    return {"low": low, "high": high, "n_low": int(s.size), "n_high": int(hi.size), "drop": float(drop),
            "p": p, "n_boot": int(boot.size), "s_lo": int(s_lo), "s_hi": int(s_hi)}
