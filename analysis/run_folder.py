"""Reading a run folder written by ``engines/run/runner.py`` (no YADE import).

A run folder holds ``manifest.json`` (scene, parameters ``{name: {value, unit,
given}}``, ``info``, ``status``, ``steps``, ``t_sim``, ``wall_s`` ...),
``timeseries.csv``, ``snapshots/`` (index ``snapshots.csv`` with columns
``index,t,step,particles,bonds`` naming ``NNNN_particles.csv``
(``id,x,y,z,radius,mass,vx,vy,vz``) and ``NNNN_bonds.csv`` (``id1,id2`` of the
intact bonds)) and, once the scene has reported, ``summary.json``.

:class:`RunFolder` reads each of these on first use and keeps it; every reading
problem (missing or torn file, missing column, unknown id, run not complete
where that is asked) raises :class:`RunFolderError` naming the folder and file.
Snapshots are numbered by their row in the index (0 = first, -1 = last).

:func:`read_snapshot` reads one particles/bonds file pair into a
:class:`Snapshot` of arrays, with the bonds as indices into the particle arrays.
:func:`split_argv` separates positional run-folder arguments from ``key=value``
words for :func:`engines.run.params.parse`.
"""
from __future__ import annotations

import json
import os
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pandas as pd

from engines.run.params import ParamError, parse

PARTICLE_COLUMNS = ("id", "x", "y", "z", "radius", "mass", "vx", "vy", "vz")
BOND_COLUMNS = ("id1", "id2")


class RunFolderError(ValueError):
    """A run folder (or one of its files) is missing, unreadable or not as required."""


@contextmanager
def as_argument(name):
    """Inside the block, a RunFolderError becomes the ParamError of the command-line argument
    ``name`` that gave the folder (a script's main reports it in one line, exit 2)."""
    try:
        yield
    except RunFolderError as e:
        raise ParamError(name, str(e)) from None


def split_argv(argv):
    """(positional, words): a word is positional if it has no ``=`` or names an existing
    folder (run folders may have ``=`` in their names); the rest are ``key=value``."""
    positional, words = [], []
    for a in argv:
        (positional if "=" not in a or os.path.isdir(a) else words).append(a)
    return positional, words


def parse_command_line(argv, table, what, name="RUN_DIR", exist=False):
    """(run folders, options) of an analysis command line: the ``key=value`` words parsed with
    ``table`` (engines.run.params), then a ParamError naming ``name`` unless at least one folder
    (``what``, e.g. "glen_creep run folder") is given, and with ``exist`` unless each one exists."""
    dirs, words = split_argv(argv)
    opts, _ = parse(table, words)
    if not dirs:
        raise ParamError(name, f"give at least one {what}")
    for d in dirs if exist else ():
        if not os.path.isdir(d):
            raise ParamError(name, f"no folder {d}")
    return dirs, opts


def write_page(md, head, text, doc=None, fig=None):
    """Write a study's markdown page ``md`` (``head`` then ``text``, with ``fig`` embedded by a link
    relative to the page) and, with ``doc``, its numbers as JSON beside it (same name, .json) for
    make results."""
    if fig:
        text += f"\n\n![{os.path.splitext(os.path.basename(fig))[0]}]({os.path.relpath(fig, os.path.dirname(os.path.abspath(md)))})"
    with open(md, "w") as f:
        f.write(head + text + "\n")
    if doc is not None:
        with open(os.path.splitext(md)[0] + ".json", "w") as f:
            json.dump(doc, f, indent=1)


# --------------------------------------------------------------------------- snapshots
@dataclass(frozen=True)
class Snapshot:
    """One snapshot: N particles and their intact bonds (SI units).

    ids : (N,) int      particle ids as written by the scene, in file order
    pos : (N, 3) float  positions, m
    radius : (N,) float radii, m
    mass : (N,) float   masses, kg
    vel : (N, 3) float  velocities, m/s
    bonds : (m, 2) int  intact bonds as *indices* into the arrays above
    bond_ids : (m, 2) int the same bonds as particle ids
    """

    ids: np.ndarray
    pos: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    vel: np.ndarray
    bonds: np.ndarray
    bond_ids: np.ndarray

    @property
    def n_particles(self) -> int:
        return len(self.ids)

    def index_of(self, ids) -> np.ndarray:
        """Indices (into this snapshot's arrays) of the particle ``ids`` (any shape);
        an id absent from the snapshot raises ValueError."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.size == 0:
            return np.zeros(ids.shape, dtype=np.int64)
        if self.n_particles == 0:
            raise ValueError("ids given but the snapshot has no particles")
        order = np.argsort(self.ids, kind="stable")
        sorted_ids = self.ids[order]
        pos = np.clip(np.searchsorted(sorted_ids, ids), 0, len(sorted_ids) - 1)
        bad = sorted_ids[pos] != ids
        if np.any(bad):
            raise ValueError(f"unknown particle id {int(ids[bad].ravel()[0])}")
        return order[pos]


def _read_csv(path, columns, what) -> pd.DataFrame:
    try:
        df = pd.read_csv(path, skipinitialspace=True)
    except (OSError, ValueError) as e:
        raise RunFolderError(f"{what} file {path}: {e}") from None
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise RunFolderError(f"{what} file {path}: missing column(s) {missing}")
    return df


def read_particles(path) -> pd.DataFrame:
    """A particles CSV as a DataFrame (columns id,x,y,z,radius,mass,vx,vy,vz checked)."""
    return _read_csv(path, PARTICLE_COLUMNS, "particles")


def read_snapshot(particles_csv, bonds_csv) -> Snapshot:
    """Read a particles CSV and an intact-bonds CSV into a :class:`Snapshot`.

    Particle ids are mapped to indices in file order.  Duplicate particle ids, or
    bonds naming an id absent from the particles file, raise RunFolderError (a
    ValueError).  A bonds file with only its header means no bonds.
    """
    p = read_particles(particles_csv)
    ids = p["id"].to_numpy(dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        raise RunFolderError(f"particles file {particles_csv}: duplicate particle ids")
    b = _read_csv(bonds_csv, BOND_COLUMNS, "bonds")
    bond_ids = b[list(BOND_COLUMNS)].to_numpy(dtype=np.int64).reshape(-1, 2)
    snap = Snapshot(ids=ids, pos=p[["x", "y", "z"]].to_numpy(dtype=float),
                    radius=p["radius"].to_numpy(dtype=float), mass=p["mass"].to_numpy(dtype=float),
                    vel=p[["vx", "vy", "vz"]].to_numpy(dtype=float),
                    bonds=np.empty((0, 2), dtype=np.int64), bond_ids=bond_ids)
    try:
        bonds = snap.index_of(bond_ids)
    except ValueError as e:
        raise RunFolderError(f"bonds file {bonds_csv}: {e}") from None
    return Snapshot(**{**snap.__dict__, "bonds": bonds.reshape(-1, 2)})


# --------------------------------------------------------------------------- the folder
class RunFolder:
    """One run folder; files are read on first use and kept."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self._cache = {}

    def __repr__(self):
        return f"RunFolder({self.path!r})"

    def file(self, *parts) -> str:
        """Path of a file in the folder."""
        return os.path.join(self.path, *parts)

    def _json(self, name):
        if name not in self._cache:
            path = self.file(name)
            try:
                with open(path) as f:
                    obj = json.load(f)
            except OSError:
                raise RunFolderError(f"run {self.path}: no {name}") from None
            except ValueError as e:
                raise RunFolderError(f"run {self.path}: {name} is not valid JSON ({e})") from None
            if not isinstance(obj, dict):
                raise RunFolderError(f"run {self.path}: {name} is not a JSON object")
            self._cache[name] = obj
        return self._cache[name]

    # ------------------------------------------------------------ manifest
    @property
    def manifest(self) -> dict:
        """The manifest (dict); raises if it is missing or torn."""
        m = self._json("manifest.json")
        if not {"status", "parameters"} <= set(m):
            raise RunFolderError(f"run {self.path}: manifest.json has no status/parameters")
        return m

    def is_run(self) -> bool:
        """True if the folder holds a readable manifest."""
        try:
            self.manifest
        except RunFolderError:
            return False
        return True

    @property
    def params(self) -> dict:
        """Parameter values {name: value} from the manifest."""
        return {k: (v["value"] if isinstance(v, dict) and "value" in v else v)
                for k, v in self.manifest["parameters"].items()}

    def require_params(self, *names) -> dict:
        """{name: value} of ``names`` from the manifest; raises RunFolderError naming every one it lacks."""
        p = self.params
        missing = [n for n in names if n not in p]
        if missing:
            raise RunFolderError(f"run {self.path}: its manifest records no {', '.join(missing)}")
        return {n: p[n] for n in names}

    @property
    def units(self) -> dict:
        """Parameter units {name: unit} from the manifest."""
        return {k: v.get("unit") for k, v in self.manifest["parameters"].items() if isinstance(v, dict)}

    @property
    def info(self) -> dict:
        """The scene's derived information (manifest ``info``; {} if none)."""
        return self.manifest.get("info") or {}

    @property
    def status(self) -> str:
        """``running``, ``failed`` or ``complete``."""
        return self.manifest["status"]

    @property
    def complete(self) -> bool:
        return self.status == "complete"

    def require_complete(self):
        """Raise RunFolderError unless the run is complete (returns self)."""
        if not self.complete:
            reason = self.manifest.get("reason")
            raise RunFolderError(f"run {self.path} is {self.status}, not complete"
                                 + (f" ({reason})" if reason else ""))
        return self

    # ------------------------------------------------------------ summary, timeseries
    def has_summary(self) -> bool:
        return os.path.isfile(self.file("summary.json"))

    @property
    def summary(self) -> dict:
        """summary.json (dict); raises if it is missing or torn."""
        return self._json("summary.json")

    def has_timeseries(self) -> bool:
        return os.path.isfile(self.file("timeseries.csv"))

    @property
    def timeseries(self) -> pd.DataFrame:
        """timeseries.csv as a DataFrame (t, step, Ekin, ... plus scene columns)."""
        if "timeseries" not in self._cache:
            try:
                self._cache["timeseries"] = pd.read_csv(self.file("timeseries.csv"))
            except (OSError, ValueError) as e:
                raise RunFolderError(f"run {self.path}: timeseries.csv: {e}") from None
        return self._cache["timeseries"]

    # ------------------------------------------------------------ snapshots
    @property
    def snapshots(self) -> pd.DataFrame:
        """The snapshot index (columns index, t, step, particles, bonds), one row per snapshot."""
        if "snapshots" not in self._cache:
            df = _read_csv(self.file("snapshots", "snapshots.csv"), ("t", "particles", "bonds"), "snapshot index")
            self._cache["snapshots"] = df.reset_index(drop=True)
        return self._cache["snapshots"]

    def __len__(self):
        """Number of snapshots."""
        return len(self.snapshots)

    @property
    def snapshot_times(self) -> np.ndarray:
        """Simulated times of the snapshots, s."""
        return self.snapshots["t"].to_numpy(dtype=float)

    def _row(self, k):
        idx = self.snapshots
        if not -len(idx) <= k < len(idx):
            raise RunFolderError(f"run {self.path}: no snapshot {k} ({len(idx)} snapshots)")
        return idx.iloc[k]

    def snapshot_time(self, k) -> float:
        return float(self._row(k)["t"])

    def snapshot_files(self, k):
        """(particles_csv, bonds_csv) paths of snapshot k."""
        row = self._row(k)
        return self.file("snapshots", row["particles"]), self.file("snapshots", row["bonds"])

    def nearest_snapshot(self, t) -> int:
        """Number of the snapshot nearest in time to ``t`` (s); the first of equally near ones."""
        times = self.snapshot_times
        if times.size == 0:
            raise RunFolderError(f"run {self.path}: no snapshots")
        return int(np.argmin(np.abs(times - float(t))))

    def particles(self, k) -> pd.DataFrame:
        """Snapshot k's particles file as a DataFrame (id,x,y,z,radius,mass,vx,vy,vz)."""
        return read_particles(self.snapshot_files(k)[0])

    def snapshot(self, k) -> Snapshot:
        """Snapshot k as arrays (:class:`Snapshot`, bonds as particle indices)."""
        return read_snapshot(*self.snapshot_files(k))


def subruns(folder):
    """The run folders (readable manifest) directly inside ``folder``, sorted by name."""
    out = []
    for name in sorted(os.listdir(folder)):
        r = RunFolder(os.path.join(folder, name))
        if os.path.isdir(r.path) and r.is_run():
            out.append(r)
    return out
