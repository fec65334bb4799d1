"""Outline and mesh geometry of the spreading block, in plain numpy.

Outlines are closed polygons ``P`` of shape (N, 2) holding (x, z), counter-
clockwise; the bed is z = 0.  Nothing here imports DOLFIN.
"""
import numpy as np


def polygon_area(P):
    """Signed area of a closed polygon (shoelace; > 0 counter-clockwise)."""
    x, z = P[:, 0], P[:, 1]
    return 0.5 * float(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))


def describe(P, H, tol=1e-9):
    """Height, extent at the bed (|z| <= tol H), overall extent and area of an outline."""
    bed = P[np.abs(P[:, 1]) <= tol * H]
    return dict(height=float(P[:, 1].max()),
                base_width=float(bed[:, 0].max() - bed[:, 0].min()) if len(bed) else 0.0,
                max_width=float(P[:, 0].max() - P[:, 0].min()),
                area=polygon_area(P))


def signed_areas(x, cells):
    """Signed areas of the triangles ``cells`` (M, 3) of the vertices ``x`` (N, 2)."""
    a, b, cc = x[cells[:, 0]], x[cells[:, 1]], x[cells[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (cc[:, 1] - a[:, 1])
                  - (b[:, 1] - a[:, 1]) * (cc[:, 0] - a[:, 0]))


def boundary_path(edges, x):
    """Ordered vertex indices along boundary edges, from the vertex at (0, 0).

    ``edges`` are (v0, v1) pairs of the boundary; ``x`` (N, 2) the vertex
    coordinates.  The walk leaves (0, 0) along the bed towards +x and follows
    the edges until it is back at the start (a closed boundary) or at an open
    end (the half block, whose centre line is not among the edges)."""
    adj = {}
    for v0, v1 in edges:
        adj.setdefault(v0, []).append(v1)
        adj.setdefault(v1, []).append(v0)
    start = int(np.where((x[:, 0] == 0.0) & (x[:, 1] == 0.0))[0][0])
    nb = adj[start]
    nxt = max(nb, key=lambda j: x[j, 0])
    path = [start, nxt]
    while True:
        cur, prev = path[-1], path[-2]
        cand = [j for j in adj[cur] if j != prev]
        if not cand:
            break  # open path end (half mesh: top of centre line)
        j = cand[0]
        if j == start:
            break
        path.append(j)
    return np.array(path, dtype=int)


def mirror_half_outline(P):
    """Full-block outline from the half outline (0,0) -> bed -> side -> top -> (0, top):
    the mirror image about x = 0 appended without repeating the two points on x = 0."""
    M = P[::-1].copy()
    M[:, 0] *= -1.0
    return np.vstack([P, M[1:-1]])


def point_segment_dist(pts, A, B):
    """Distance of each point in pts (N,2) to the nearest segment A[i]-B[i] (M,2)."""
    AB = B - A
    L2 = np.maximum(np.sum(AB * AB, axis=1), 1e-300)
    AP = pts[:, None, :] - A[None, :, :]
    t = np.clip(np.sum(AP * AB[None], axis=2) / L2[None], 0.0, 1.0)
    proj = A[None] + t[..., None] * AB[None]
    return np.sqrt(np.min(np.sum((pts[:, None, :] - proj) ** 2, axis=2), axis=1))


def densify(P, h):
    """Closed polygon P (N,2) -> points with spacing <= h along every edge."""
    Q = np.roll(P, -1, axis=0)
    pts = []
    for a, b in zip(P, Q):
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / h)))
        t = np.arange(m)[:, None] / m
        pts.append(a + t * (b - a))
    return np.vstack(pts)


def outline_distance(P, Q, h=None):
    """Symmetric Hausdorff distance between two closed polygons.

    Both are densified to spacing <= h (default: 1/2000 of their height) and
    each point's distance to the other polygon's edges is taken."""
    if h is None:
        h = max(P[:, 1].max(), Q[:, 1].max()) / 2000.0
    d1 = point_segment_dist(densify(P, h), Q, np.roll(Q, -1, axis=0)).max()
    d2 = point_segment_dist(densify(Q, h), P, np.roll(P, -1, axis=0)).max()
    return float(max(d1, d2))


def upper_surface(P, H):
    """Upper boundary (right base corner -> top -> left base corner) as
    (x increasing, z); None if it is not a single-valued z(x)."""
    bed = np.where(np.abs(P[:, 1]) <= 1e-9 * H)[0]
    i_r = bed[np.argmax(P[bed, 0])]
    i_l = bed[np.argmin(P[bed, 0])]
    if i_r <= i_l:
        U = P[i_r:i_l + 1]
    else:
        U = np.vstack([P[i_r:], P[:i_l + 1]])
    U = U[::-1]
    if np.any(np.diff(U[:, 0]) <= 0):
        return None
    return U


def profile_difference(P, Q, H, npts=2001):
    """Max vertical distance |z_P(x) - z_Q(x)| of the upper surfaces over their common x range
    (nan where either is not a single-valued z(x))."""
    Up, Uq = upper_surface(P, H), upper_surface(Q, H)
    if Up is None or Uq is None:
        return float("nan")
    lo = max(Up[0, 0], Uq[0, 0])
    hi = min(Up[-1, 0], Uq[-1, 0])
    xs = np.linspace(lo, hi, npts)
    return float(np.max(np.abs(np.interp(xs, Up[:, 0], Up[:, 1])
                               - np.interp(xs, Uq[:, 0], Uq[:, 1]))))
