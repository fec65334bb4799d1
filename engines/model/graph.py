"""Connected components of the intact-bond graph (numpy/scipy; no YADE import).

The graph's vertices are the particles ``0..n-1`` and its edges the intact bonds.
A *fragment* is a connected component; a particle without intact bonds is a
fragment of size 1.
"""
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def components(n, pairs):
    """Connected components of the undirected graph on vertices ``0..n-1``.

    Parameters
    ----------
    n : int
        Number of vertices (particles), >= 0.
    pairs : array_like, shape (m, 2)
        Edges (intact bonds) as pairs of vertex *indices* in ``[0, n)``; None or
        empty means no edges.  Duplicate edges, both orientations of an edge and
        self-loops are harmless.

    Returns
    -------
    labels : ndarray of int64, shape (n,)
        Component of each vertex, numbered ``0..k-1`` in the order of each
        component's smallest vertex (vertex 0 is in component 0).
    sizes : ndarray of int64, shape (k,)
        Vertices per component, so ``k = len(sizes)`` is the number of fragments
        and ``sizes[labels]`` each vertex's fragment size; isolated vertices are
        components of size 1, and ``sizes.sum() == n``.

    Raises ValueError for n < 0, pairs not of shape (m, 2) or an index outside [0, n).
    """
    n = int(n)
    if n < 0:
        raise ValueError("n must be >= 0")
    b = np.asarray(pairs if pairs is not None else np.empty((0, 2)), dtype=np.int64)
    if b.size == 0:
        b = np.empty((0, 2), dtype=np.int64)
    if b.ndim != 2 or b.shape[1] != 2:
        raise ValueError(f"pairs must have shape (m, 2), got {b.shape}")
    if len(b) and (b.min() < 0 or b.max() >= n):
        raise ValueError(f"pair index out of range [0, {n})")
    if n == 0:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    adj = coo_matrix((np.ones(len(b)), (b[:, 0], b[:, 1])), shape=(n, n))
    k, raw = connected_components(adj, directed=False)
    # renumber by smallest vertex (scipy numbers in the same order; this makes it a contract)
    first = np.full(k, n, dtype=np.int64)
    np.minimum.at(first, raw, np.arange(n))
    rank = np.empty(k, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(k)
    labels = rank[raw]
    return labels, np.bincount(labels, minlength=k).astype(np.int64)
