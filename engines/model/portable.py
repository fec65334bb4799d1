"""Elementwise functions whose results do not depend on the CPU: built from +, -, *, /, sqrt and exact
exponent shifts only, which IEEE 754 rounds the same way on every machine and numpy never fuses.

numpy 1.24 evaluates expm1, exp, log, power, arctan2, sin, cos, ... with other kernels on a CPU with AVX-512
(SVML and its own AVX-512 loops) than without, and their last bits differ (tests/test_portable.py shows it on
such a CPU).  A melt decision compares a probability with a random number and a flip compares summed angles
with a threshold, so one flipped last bit sends a creep run down another trajectory.  The creep maths uses
these instead.  Accuracy against Python's math (tests/test_portable.py): expm1 within 4 units in the last place
for x <= 0 (16 for 0 < x <= 5), arctan2 within 4.
"""
import math

import numpy as np

_INV_FACT = [1.0 / math.factorial(k) for k in range(1, 21)]       # 1/1! .. 1/20!
_ATAN_TERMS = 14                                                    # t - t^3/3 + ... - t^27/27 after reduction


def expm1(x):
    """exp(x) - 1 for an array x [-]: Taylor series on x / 2^m (|x / 2^m| < 1/2), then m doublings
    expm1(2y) = e (e + 2).  Below -40 the result is -1 to double precision."""
    x = np.asarray(x, dtype=float)
    _, ex = np.frexp(x)
    m = np.maximum(ex + 1, 0)
    y = np.ldexp(x, -m)
    e = np.full_like(y, _INV_FACT[-1])
    for c in reversed(_INV_FACT[:-1]):     # Horner, in place (the same operations in the same order)
        e *= y
        e += c
    e *= y
    for i in range(int(m.max(initial=0))):
        more = m > i
        e = np.where(more, e * (e + 2.0), e)
    return np.where(x < -40.0, -1.0, e)


def _atan_unit(t):
    """atan(t) for 0 <= t <= 1: two half-angle reductions t / (1 + sqrt(1 + t^2)) (to t <= tan(pi/16)),
    then the odd series."""
    w = np.empty_like(t)
    for _ in range(2):                     # in place: the same operations in the same order as
        np.multiply(t, t, out=w)           # t / (1 + sqrt(1 + t^2)), without temporaries
        w += 1.0
        np.sqrt(w, out=w)
        w += 1.0
        t = t / w
    t2 = np.multiply(t, t, out=w)
    s = np.full_like(t, (-1.0) ** (_ATAN_TERMS - 1) / (2 * _ATAN_TERMS - 1))
    for k in range(_ATAN_TERMS - 2, -1, -1):
        s *= t2
        s += (-1.0) ** k / (2 * k + 1)
    s *= 4.0 * t
    return s


def arctan2(y, x):
    """The angle [rad] of the point (x, y), in [-pi, pi] (0 at the origin), as np.arctan2 up to signed zeros."""
    y, x = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(x, dtype=float))
    ay, ax = np.abs(y), np.abs(x)
    low = ay <= ax
    big = np.where(low, ax, ay)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(big > 0, np.where(low, ay, ax) / np.where(big > 0, big, 1.0), 0.0)
    a = _atan_unit(t)
    a = np.where(low, a, math.pi / 2 - a)
    a = np.where(x < 0, math.pi - a, a)
    return np.where(y < 0, -a, a)
