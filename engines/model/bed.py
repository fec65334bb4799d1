"""Bed geometry of the slope scene (pure numpy, no YADE): anchored intervals along
the bed, the tiles that cover it, and the overburden forces on the upper edge
(paper Sect. 3, Figs. 5-7; engines/yade/bed.py puts them into YADE).
"""
import numpy as np

APRON_A = 10.0     # frictionless bed upslope of the block [particle diameters] (choice)


def anchor_intervals(L, top, fraction, count, extra=()):
    """Anchored intervals [(x0, x1), ...] along the bed (from the upper edge).

    ``top`` metres from the upper edge, then ``fraction`` of the rest of the base
    (top .. L) in ``count`` equal patches, each centred in one of ``count`` equal
    parts (fraction 1: the whole base), plus the ``extra`` flat list of pairs."""
    iv = []
    if top > 0:
        iv.append((0.0, float(top)))
    lower = L - top
    if fraction > 0 and lower > 0:
        part = lower / count
        w = fraction * part
        for k in range(count):
            c = top + (k + 0.5) * part
            iv.append((c - 0.5 * w, c + 0.5 * w))
    ex = list(extra)
    for k in range(0, len(ex) - 1, 2):
        iv.append((float(ex[k]), float(ex[k + 1])))
    return merge(iv)


def merge(iv):
    out = []
    for a, b in sorted(iv):
        if out and a <= out[-1][1] + 1e-9:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def tiles(x_lo, x_hi, anchors):
    """Bed tiles [(x0, x1, anchored)] covering [x_lo, x_hi] (anchors clipped)."""
    cuts = [(max(a, x_lo), min(b, x_hi)) for a, b in anchors if b > x_lo and a < x_hi]
    out, x = [], x_lo
    for a, b in cuts:
        if a > x + 1e-9:
            out.append((x, a, False))
        out.append((a, b, True))
        x = b
    if x < x_hi - 1e-9:
        out.append((x, x_hi, False))
    return out


def overburden_forces(pos, a, z_bottom, z_top, width, rho, g_normal, factor=1.0):
    """(ids, Fx) of the edge particles: the most upslope particle of each row
    (rows = distinct z; in 3D distinct (y, z) lines, sharing their row's force).

    Fx = factor rho g_normal W int p over the row's share of [z_bottom, z_top];
    the total is factor rho g_normal W (z_top - z_bottom)^2 / 2."""
    pos = np.asarray(pos, float)
    key_z = np.round(pos[:, 2] / (0.05 * a)).astype(np.int64)
    zs = np.unique(key_z)
    ids, fx = [], []
    zc = np.array([pos[key_z == k, 2].mean() for k in zs])
    edges = np.concatenate([[z_bottom], 0.5 * (zc[1:] + zc[:-1]), [z_top]])
    depth = z_top - edges
    for j, k in enumerate(zs):
        row = np.nonzero(key_z == k)[0]
        F = 0.5 * factor * rho * g_normal * width * (depth[j] ** 2 - depth[j + 1] ** 2)
        key_y = np.round(pos[row, 1] / (0.05 * a)).astype(np.int64)
        lines = np.unique(key_y)
        for ky in lines:
            sel = row[key_y == ky]
            ids.append(int(sel[np.argmin(pos[sel, 0])]))
            fx.append(F / len(lines))
    return np.array(ids, dtype=np.int64), np.array(fx)
