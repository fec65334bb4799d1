"""Fragments of a snapshot and fragment-size distributions.

A *fragment* is a connected component of the graph whose vertices are the
particles and whose edges are the intact (unbroken) cohesive bonds
(:func:`engines.model.graph.components`); isolated particles are fragments of
size 1.  Fragment size ``s`` is either a particle count (dimensionless) or a
mass in kg.

Snapshots are the runner's pairs of CSV files (``NNNN_particles.csv`` with
``id,x,y,z,radius,mass,vx,vy,vz`` in m, kg, m/s and ``NNNN_bonds.csv`` with the
``id1,id2`` of the intact bonds), read by :mod:`analysis.run_folder`; particle
ids need not be contiguous and are mapped to indices ``0..N-1`` in file order.

numpy/scipy/pandas only; never imports YADE.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.run_folder import Snapshot, read_snapshot
from engines.model.graph import components


def fragment_labels(n_particles: int, bonds) -> np.ndarray:
    """Fragment (connected component) of each particle.

    ``bonds``: (m, 2) intact bonds as particle *indices* in [0, n_particles);
    duplicates and self-loops are harmless.  Returns (N,) int labels ``0..k-1``
    (k fragments) in the order of each fragment's first particle; isolated
    particles get a label of their own.  Bad input raises ValueError.
    """
    return components(n_particles, bonds)[0]


def fragment_sizes(n_particles: int, bonds, masses=None):
    """Fragment sizes in particle counts and, if ``masses`` (kg, shape (N,)) is given, in kg.

    Returns ``counts`` ((k,) int, indexed by the labels of :func:`fragment_labels`,
    so ``counts[labels]`` is each particle's fragment size), or ``(counts, mass)``
    with ``mass[j]`` the total mass (kg) of fragment j when ``masses`` is given.
    """
    labels, counts = components(n_particles, bonds)
    if masses is None:
        return counts
    m = np.asarray(masses, dtype=float)
    if m.shape != (int(n_particles),):
        raise ValueError(f"masses must have shape ({n_particles},), got {m.shape}")
    return counts, np.bincount(labels, weights=m, minlength=len(counts))


@dataclass(frozen=True)
class Fragments:
    """Fragments of one snapshot.

    labels : (N,) int  fragment label of each particle (index order of the snapshot)
    counts : (k,) int  particles per fragment (dimensionless size s)
    masses : (k,) float mass per fragment, kg
    """

    labels: np.ndarray
    counts: np.ndarray
    masses: np.ndarray

    @property
    def n_fragments(self) -> int:
        return len(self.counts)


def fragments_of(snap: Snapshot) -> Fragments:
    """The fragments of a :class:`analysis.run_folder.Snapshot` (labels, sizes in particles and kg)."""
    labels, counts = components(snap.n_particles, snap.bonds)
    return Fragments(labels=labels, counts=counts,
                     masses=np.bincount(labels, weights=snap.mass, minlength=len(counts)))


def fragments_from_snapshot(particles_csv, bonds_csv) -> Fragments:
    """Read a snapshot's particles and bonds files and return its fragments."""
    return fragments_of(read_snapshot(particles_csv, bonds_csv))


@dataclass(frozen=True)
class BinnedDistribution:
    """Log-binned size distribution n(s).

    centres : geometric bin centres (same unit as the sizes)
    n       : n(s), fragments per unit size, normalised as documented in
              :func:`log_binned_distribution`
    err     : Poisson (sqrt(count)) error of ``n``
    counts  : fragments in each bin
    widths  : bin widths (number of integers in the bin for integer sizes)
    lo, hi  : bin limits; integer bins hold lo <= s <= hi, continuous bins lo <= s < hi
    """

    centres: np.ndarray
    n: np.ndarray
    err: np.ndarray
    counts: np.ndarray
    widths: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def log_binned_distribution(sizes, bins_per_decade: int = 5, s_min=1,
                            normalise: str = "fragments", discrete=None) -> BinnedDistribution:
    """Logarithmically binned fragment-size distribution n(s).

    Bin edges are ``s_min * 10**(k / bins_per_decade)``.  Sizes below
    ``s_min`` are ignored.  Bins run up to the largest size; empty bins are
    kept (n = 0, err = 0).

    For integer sizes (particle counts; detected automatically unless
    ``discrete`` is given) the edges are rounded up to integers, bins that
    would hold no integer are merged away, bin ``j`` holds the integers
    ``lo[j] .. hi[j]``, its width is the number of those integers and its
    centre is ``sqrt(lo * hi)``.  For continuous sizes (masses, kg) the width
    is the difference of the edges and the centre their geometric mean.

    Normalisation (so that n(s) is a density):

    * ``"fragments"`` (default): ``n = counts / (width * N)``, N the number of
      fragments with s >= s_min; then ``sum(n * widths) == 1`` and n(s) is the
      probability per unit size.
    * ``"none"``: ``n = counts / width``, fragments per unit size;
      ``sum(n * widths) == N``.

    Errors are Poisson: ``err = sqrt(counts)`` scaled like ``n``.
    """
    s = np.asarray(sizes, dtype=float).ravel()
    if bins_per_decade <= 0:
        raise ValueError("bins_per_decade must be > 0")
    if not s_min > 0:
        raise ValueError("s_min must be > 0")
    if normalise not in ("fragments", "none"):
        raise ValueError("normalise must be 'fragments' or 'none'")
    s = s[s >= s_min]
    if discrete is None:
        discrete = bool(np.all(s == np.round(s)))
    if s.size == 0:
        e = np.empty(0)
        return BinnedDistribution(e, e, e, e.astype(np.int64), e, e, e)
    n_dec = np.log10(s.max() / s_min)
    n_bins = int(np.floor(n_dec * bins_per_decade + 1e-9)) + 1
    edges = s_min * 10.0 ** (np.arange(n_bins + 1) / bins_per_decade)
    if discrete:
        ie = np.unique(np.ceil(edges - 1e-9).astype(np.int64))
        ie[0] = int(np.ceil(s_min - 1e-9))
        if ie[-1] <= s.max():
            ie = np.append(ie, int(s.max()) + 1)
        lo, hi = ie[:-1], ie[1:] - 1
        widths = (hi - lo + 1).astype(float)
        centres = np.sqrt(lo * hi.astype(float))
        counts = np.histogram(s, bins=ie.astype(float) - 0.5)[0]
        lo, hi = lo.astype(float), hi.astype(float)
    else:
        lo, hi = edges[:-1], edges[1:]
        widths = hi - lo
        centres = np.sqrt(lo * hi)
        counts = np.histogram(s, bins=edges)[0]
    scale = widths * (s.size if normalise == "fragments" else 1.0)
    return BinnedDistribution(centres=centres, n=counts / scale, err=np.sqrt(counts) / scale,
                              counts=counts.astype(np.int64), widths=widths, lo=lo, hi=hi)
