#!/usr/bin/python3
"""Fig. 4 comparison: particle spreading run against the full-Stokes FEM outline.

    /usr/bin/python3 analysis/spreading_compare.py run=RUN_DIR [out=DIR] [fig=PNG]
                     [fem_cache=data/fem_fig4] [h=PIXEL_m] [close=FRACTION_OF_a]

RUN_DIR is a ``yade_scripts/spreading.py`` output (manifest.json, snapshots/;
an incomplete run is compared at the snapshots it has, with a warning).
Imports no YADE; the FEM (analysis/fem/, DOLFIN) runs only when
its cached result for the same block is missing.

Particle outline (the choice made here)
---------------------------------------
Each snapshot's particle discs (radius r, in the x-z plane) are rasterised on a
square pixel grid of side ``h`` (default a/20) and the union is closed
morphologically with a disc of radius ``close`` x a (default 0.6 a): the closing
fills the lattice interstices, the gaps of stretched bonds (up to 1.2 a) and
the scallops between boundary discs; interior holes are then filled and the
mask is cut at the bed (z >= 0).  This occupancy mask is the particle "area".
The FEM outline polygon is rasterised on the same grid (pixel centres inside the
polygon), and

* area error = (pixels in exactly one of the two masks) x h^2 / FEM block area,
  i.e. the area between the two outlines divided by the block's area;
* height = top of the mask (the highest disc top above the bed z = 0);
* base width = x extent of the bottom layer (centres below z_min + a/2) plus a,
  the same convention as spreading.py's summary.

The FEM block is the particle block's effective size (manifest
``block_size_effective_m``: the area and mass the particles stand for), so both
carry the same ice; at t = 0 the area error measures the lattice
representation alone (jagged sides of the triangular rows, disc tops).

Outputs (in ``out``, default RUN_DIR/compare): ``fig4_compare.csv``,
``fig4_compare.md`` (markdown table) and the figure (default
figures/fig4_spreading.png): FEM outline markers over the particle area.
Bad arguments: one line naming the parameter, exit 2, before anything is written.
"""
import hashlib
import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
from analysis.run_folder import RunFolder, RunFolderError, as_argument  # noqa: E402
from engines.model.constants import SECONDS_PER_YEAR  # noqa: E402
from engines.run import params  # noqa: E402

FEM_DEFAULT_CACHE = os.path.join(ROOT, "data", "fem_fig4")
FEM_KEYS = ("width", "height", "rho", "g", "A", "n", "cells", "dt_years", "solver")
PARAMS = {
    "run": params.Param("run", str, "", "-", "output folder of yade_scripts/spreading.py (required)",
                        "make fig4"),
    "out": params.Param("out", str, "", "-", "folder of fig4_compare.csv/.md (empty: RUN_DIR/compare)", "choice"),
    "fig": params.Param("fig", str, "", "-", "the figure (empty: figures/fig4_spreading.png in the checkout)",
                        "choice"),
    "fem_cache": params.Param("fem_cache", str, FEM_DEFAULT_CACHE, "-", "folder of the cached FEM outlines",
                              "choice"),
    "h": params.Param("h", float, 0.0, "m", "pixel side of the outline masks (0: a/20)", "choice",
                      lo=0, hi=1e3),
    "close": params.Param("close", float, 0.6, "a", "radius of the morphological closing of the particle "
                          "discs, in particle diameters", "choice (fills the lattice gaps, < 1.2 a)", lo=0, hi=10),
}


# --------------------------------------------------------------------------- grid / masks
class Grid:
    """Pixel grid: centres x0 + (i + 1/2) h, z0 + (j + 1/2) h; masks are [j, i] (z rows)."""

    def __init__(self, x0, x1, z0, z1, h):
        self.h = float(h)
        self.x0, self.z0 = float(x0), float(z0)
        self.nx = max(1, int(math.ceil((x1 - x0) / h)))
        self.nz = max(1, int(math.ceil((z1 - z0) / h)))
        self.xc = self.x0 + (np.arange(self.nx) + 0.5) * self.h
        self.zc = self.z0 + (np.arange(self.nz) + 0.5) * self.h

    @classmethod
    def around(cls, bounds, h, pad):
        """Grid covering bounds (xmin, xmax, zmin, zmax) plus pad, aligned to multiples of h."""
        x0 = math.floor((bounds[0] - pad) / h) * h
        x1 = math.ceil((bounds[1] + pad) / h) * h
        z0 = math.floor((bounds[2] - pad) / h) * h
        z1 = math.ceil((bounds[3] + pad) / h) * h
        return cls(x0, x1, z0, z1, h)

    def extent(self):
        return (self.x0, self.x0 + self.nx * self.h, self.z0, self.z0 + self.nz * self.h)


def polygon_mask(P, grid):
    """Pixels whose centre lies inside the closed polygon P (N, 2)."""
    from matplotlib.path import Path
    X, Z = np.meshgrid(grid.xc, grid.zc)
    inside = Path(np.asarray(P, float)).contains_points(np.column_stack([X.ravel(), Z.ravel()]))
    return inside.reshape(grid.nz, grid.nx)


def disc_structure(radius, h):
    k = int(math.ceil(radius / h))
    ii, jj = np.mgrid[-k:k + 1, -k:k + 1]
    return (ii * ii + jj * jj) * h * h <= radius * radius


def particle_mask(x, z, r, grid, close_radius=0.0, bed=0.0):
    """Occupancy mask of the discs (x, z, r), closed with a disc of radius close_radius,
    holes filled, cut below the bed (z < bed; None: no cut)."""
    from scipy import ndimage
    x, z, r = (np.asarray(v, float) for v in (x, z, r))
    m = np.zeros((grid.nz, grid.nx), bool)
    h = grid.h
    for xi, zi, ri in zip(x, z, r):
        i0 = max(0, int((xi - ri - grid.x0) / h))
        i1 = min(grid.nx, int((xi + ri - grid.x0) / h) + 2)
        j0 = max(0, int((zi - ri - grid.z0) / h))
        j1 = min(grid.nz, int((zi + ri - grid.z0) / h) + 2)
        if i0 >= i1 or j0 >= j1:
            continue
        dx = grid.xc[i0:i1][None, :] - xi
        dz = grid.zc[j0:j1][:, None] - zi
        m[j0:j1, i0:i1] |= dx * dx + dz * dz <= ri * ri
    if close_radius > 0:
        s = disc_structure(close_radius, h)
        k = s.shape[0]
        pad = np.pad(m, k)
        m = ndimage.binary_closing(pad, structure=s)[k:-k, k:-k]
    m = ndimage.binary_fill_holes(m)
    if bed is not None:
        m &= (grid.zc >= bed)[:, None]
    return m


def mask_area(m, grid):
    return float(m.sum()) * grid.h ** 2


def mask_height(m, grid, bed=0.0):
    rows = np.nonzero(m.any(axis=1))[0]
    return float(grid.zc[rows.max()] + 0.5 * grid.h - bed) if len(rows) else 0.0


def area_between(m1, m2, grid):
    """Area of the symmetric difference of two masks on the same grid (m^2)."""
    return float(np.logical_xor(m1, m2).sum()) * grid.h ** 2


def outline_metrics(m_part, m_ref, grid, ref_area):
    """Area between the outlines and its ratio to ref_area."""
    d = area_between(m_part, m_ref, grid)
    return {"area_between_m2": d, "area_error": d / ref_area}


def base_width(x, z, a):
    """x extent of the bottom layer (centres within a/2 of the lowest) plus one diameter."""
    x, z = np.asarray(x), np.asarray(z)
    b = x[z < z.min() + 0.5 * a]
    return float(b.max() - b.min() + a)


# --------------------------------------------------------------------------- particle run
def load_run(run_dir):
    """Snapshots of a spreading run: dict(a, A, A_phys, rho, g, size, status, params, wall_s, reason,
    snaps=[(t_sim, t_years, particles DataFrame)], t_reached_years, out_years).  Raises
    RunFolderError if the folder has no manifest or snapshot index."""
    rf = RunFolder(run_dir)
    m, p = rf.manifest, rf.params
    missing = [k for k in ("a", "A", "A_phys", "rho", "g") if k not in p] + \
        ([] if "block_size_effective_m" in rf.info else ["info.block_size_effective_m"])
    if missing:
        raise RunFolderError(f"run {run_dir} is not a spreading run (no {missing[0]})")
    scale = p["A"] / p["A_phys"]
    snaps = []
    for k in range(len(rf)):
        t = rf.snapshot_time(k)
        snaps.append((t, t * scale / SECONDS_PER_YEAR, rf.particles(k)))
    return {"a": p["a"], "A": p["A"], "A_phys": p["A_phys"], "rho": p["rho"], "g": p["g"],
            "size": m["info"]["block_size_effective_m"], "status": m["status"], "params": p,
            "wall_s": m.get("wall_s"), "reason": m.get("reason"), "snaps": snaps,
            "t_reached_years": float(m.get("t_sim") or 0.0) * scale / SECONDS_PER_YEAR, "out_years": p.get("out_years", [0, 3, 5, 7])}


def pick(snaps, years, tol=0.02):
    """The snapshot nearest each requested physical time (within tol x max(1, t) years)."""
    out = {}
    for y in years:
        best = min(snaps, key=lambda s: abs(s[1] - y))
        if abs(best[1] - y) <= tol * max(1.0, y):
            out[y] = best
    return out


# --------------------------------------------------------------------------- FEM (cached)
def fem_params(width, height, rho, g, A, out_years=(0.0, 3.0, 5.0, 7.0)):
    from analysis.fem.params import DEFAULTS
    p = dict(DEFAULTS)
    p.update(width=float(width), height=float(height), rho=float(rho), g=float(g), A=float(A),
             out_years=tuple(float(y) for y in out_years), t_end_years=float(max(out_years)))
    return p


def fem_cache_path(p, cache_dir):
    key = json.dumps({k: p[k] for k in FEM_KEYS + ("out_years",)}, sort_keys=True, default=list)
    tag = hashlib.sha1(key.encode()).hexdigest()[:10]
    return os.path.join(cache_dir, f"fem_W{p['width']:.3f}_H{p['height']:.3f}_{tag}.json")


def fem_outlines(width, height, rho=917.0, g=9.81, A=2.4e-24, out_years=(0.0, 3.0, 5.0, 7.0),
                 cache_dir=FEM_DEFAULT_CACHE, verbose=True):
    """FEM outlines {t_years: (N, 2) array} plus its summary; run once, then read from the cache."""
    p = fem_params(width, height, rho, g, A, out_years)
    path = fem_cache_path(p, cache_dir)
    if not os.path.exists(path):
        from analysis.fem.solver import run_spreading
        if verbose:
            print(f"FEM: running the FEM (W={width:.3f} m, H={height:.3f} m) -> {path}", flush=True)
        res = run_spreading(**p)
        doc = {"params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in p.items()},
               "wall_time_s": res.wall_time_s, "dolfin_version": res.dolfin_version,
               "snapshots": [{"t_years": s.t_years, "height_m": s.height, "base_width_m": s.base_width,
                              "area_m2": s.area, "outline": s.outline.tolist()} for s in res.snapshots]}
        os.makedirs(cache_dir, exist_ok=True)
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f)
        os.replace(tmp, path)
    with open(path) as f:
        doc = json.load(f)
    snaps = {float(s["t_years"]): dict(s, outline=np.asarray(s["outline"])) for s in doc["snapshots"]}
    return snaps, doc


# --------------------------------------------------------------------------- comparison
def compare(run, fem, h=None, close=0.6):
    """Rows of the comparison table for every out_year that both have."""
    a = run["a"]
    h = a / 20.0 if h is None else h
    chosen = pick(run["snaps"], sorted(fem))
    d0 = run["snaps"][0][2]     # the FEM block is centred on x = 0: put it on the particle block's centre
    xc = 0.5 * ((d0["x"] - d0["radius"]).min() + (d0["x"] + d0["radius"]).max())
    rows, masks = [], {}
    for y, (t_sim, t_years, df) in sorted(chosen.items()):
        F = fem[y]
        P0 = np.asarray(F["outline"], float)
        P = P0 - [0.5 * (P0[:, 0].min() + P0[:, 0].max()) - xc, 0.0]
        x, z, r = df["x"].to_numpy(), df["z"].to_numpy(), df["radius"].to_numpy()
        b = (min(P[:, 0].min(), (x - r).min()), max(P[:, 0].max(), (x + r).max()),
             min(0.0, (z - r).min()), max(P[:, 1].max(), (z + r).max()))
        g = Grid.around(b, h, pad=2 * a)
        mp = particle_mask(x, z, r, g, close_radius=close * a, bed=0.0)
        mf = polygon_mask(P, g)
        met = outline_metrics(mp, mf, g, F["area_m2"])
        hp, wp = mask_height(mp, g), base_width(x, z, a)
        rows.append({"t_years": y, "t_sim_s": t_sim, "t_years_particle": t_years,
                     "height_particle_m": hp, "height_fem_m": F["height_m"],
                     "height_diff_pct": 100.0 * (hp - F["height_m"]) / F["height_m"],
                     "base_width_particle_m": wp, "base_width_fem_m": F["base_width_m"],
                     "width_diff_pct": 100.0 * (wp - F["base_width_m"]) / F["base_width_m"],
                     "area_particle_m2": mask_area(mp, g), "area_fem_m2": F["area_m2"], **met})
        masks[y] = (g, mp, P, df)
    for y in sorted(set(fem) - set(chosen)):      # the particle run did not reach this time
        F = fem[y]
        rows.append({"t_years": y, "t_sim_s": math.nan, "t_years_particle": math.nan,
                     "height_particle_m": math.nan, "height_fem_m": F["height_m"], "height_diff_pct": math.nan,
                     "base_width_particle_m": math.nan, "base_width_fem_m": F["base_width_m"],
                     "width_diff_pct": math.nan, "area_particle_m2": math.nan, "area_fem_m2": F["area_m2"],
                     "area_between_m2": math.nan, "area_error": math.nan})
    rows.sort(key=lambda r: r["t_years"])
    return rows, masks


def write_tables(rows, out_dir, meta):
    import pandas as pd
    os.makedirs(out_dir, exist_ok=True)
    df = pd.DataFrame(rows)
    df.to_csv(os.path.join(out_dir, "fig4_compare.csv"), index=False)
    lines = [f"Fig. 4 comparison: {meta}", "",
             "| t (yr) | height particle (m) | height FEM (m) | diff | base width particle (m) | "
             "base width FEM (m) | diff | area between / block area |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if math.isnan(r["area_error"]):
            lines.append(f"| {r['t_years']:g} | not reached | {r['height_fem_m']:.2f} | - | not reached | "
                         f"{r['base_width_fem_m']:.2f} | - | - |")
            continue
        lines.append(f"| {r['t_years']:g} | {r['height_particle_m']:.2f} | {r['height_fem_m']:.2f} | "
                     f"{r['height_diff_pct']:+.1f} % | {r['base_width_particle_m']:.2f} | "
                     f"{r['base_width_fem_m']:.2f} | {r['width_diff_pct']:+.1f} % | "
                     f"{100 * r['area_error']:.1f} % |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out_dir, "fig4_compare.md"), "w") as f:
        f.write(text)
    return text


def plot(masks, rows, fig_path, title=""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ys = sorted(masks)
    fig, axes = plt.subplots(1, len(ys), figsize=(3.6 * len(ys), 3.4), sharey=True, squeeze=False)
    d0 = masks[ys[0]][3]
    xc = 0.5 * ((d0["x"] - d0["radius"]).min() + (d0["x"] + d0["radius"]).max())
    half = max(max(np.abs(masks[y][2][:, 0] - xc).max(), np.abs(masks[y][3]["x"] - xc).max() + 2) for y in ys) + 1
    zmax = max(max(masks[y][2][:, 1].max(), (masks[y][3]["z"] + masks[y][3]["radius"]).max()) for y in ys) + 2
    for ax, y in zip(axes[0], ys):
        g, mp, P, df = masks[y]
        ax.contourf(g.xc - xc, g.zc, mp.astype(float), levels=[0.5, 1.5], colors=["#9fc5e8"])
        for xi, zi, ri in zip(df["x"], df["z"], df["radius"]):
            ax.add_patch(plt.Circle((xi - xc, zi), ri, fc="#1f4e99", ec="none", alpha=0.45))
        step = max(1, len(P) // 60)
        ax.plot(P[::step, 0] - xc, P[::step, 1], "o", ms=3.0, mfc="none", mec="red", mew=1.0,
                label="FEM (full Stokes)")
        r = [q for q in rows if q["t_years"] == y][0]   # (times the run did not reach have no panel)
        ax.set_title(f"t = {y:g} yr  (area error {100 * r['area_error']:.1f} %)", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-half, half)
        ax.set_ylim(-1, zmax)
        ax.set_xlabel("x (m)")
    axes[0][0].set_ylabel("z (m)")
    axes[0][0].legend(loc="upper right", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(fig_path)), exist_ok=True)
    fig.savefig(fig_path, dpi=130)
    plt.close(fig)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    try:
        kw, _ = params.parse(PARAMS, argv)
        if not kw["run"]:
            raise params.ParamError("run", "missing (run=RUN_DIR of spreading.py)")
        with as_argument("run"):
            run = load_run(kw["run"])
        if not run["snaps"]:
            raise params.ParamError("run", f"{kw['run']} has no snapshots")
    except params.ParamError as e:
        params.fail(e)
    if run["status"] != "complete":
        print(f"warning: run {kw['run']} is {run['status']}; comparing the snapshots it has", file=sys.stderr)
    W, _, H = run["size"]
    fem, doc = fem_outlines(W, H, rho=run["rho"], g=run["g"], A=run["A_phys"], out_years=run["out_years"],
                            cache_dir=kw["fem_cache"])
    rows, masks = compare(run, fem, h=kw["h"] or None, close=kw["close"])
    if not masks:
        print("error: no snapshot of the run is at an FEM output time", file=sys.stderr)
        return 1
    out = kw["out"] or os.path.join(kw["run"], "compare")
    last = run["t_reached_years"]
    status = run["status"] + ("" if run["status"] == "complete" else
                              f", stopped at {last:.2f} yr: {run.get('reason') or 'see manifest'}")
    meta = (f"particle run `{kw['run']}` (a = {run['a']:g} m, A_sim = {run['A']:.3g}, "
            f"{len(run['snaps'][0][2])} particles, {status}); FEM {W:.2f} m x {H:.2f} m, "
            f"cells={doc['params']['cells']}, dt={doc['params']['dt_years']} yr")
    text = write_tables(rows, out, meta)
    print(text)
    fig = kw["fig"] or os.path.join(ROOT, "figures", "fig4_spreading.png")
    plot(masks, rows, fig, title=f"Block spreading: particles (blue, a = {run['a']:g} m) vs full-Stokes FEM "
                                  f"(red markers)")
    print(f"-> {out}/fig4_compare.csv, {fig}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
