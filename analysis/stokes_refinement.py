#!/usr/bin/python3
"""Convergence study for the continuum Fig. 4 reference (analysis/fem).

Runs :func:`analysis.fem.solver.run_spreading` at several mesh /
time-step levels and compares the block outline at the final time between
successive levels, as a fraction of the block height (finer level's height)::

    /usr/bin/python3 analysis/stokes_refinement.py out=DIR \
        levels=6:0.5,12:0.25,24:0.125 [any FEM key except cells, dt_years]

``levels`` is a comma-separated list of ``cells:dt_years`` pairs (cells = mesh
squares across the height), coarse to fine.  ``target`` (default 0.01) is the
wanted bound on the difference of the two finest levels; the verdict is
printed and written, never enforced.  The other keys are those of
``analysis.fem.params.TABLE``; all are parsed by ``engines.run.params``.

Metrics between successive levels at t_end:

* ``hausdorff`` - symmetric Hausdorff distance between the two outline
  polygons (both densified to spacing <= H/2000, vertex-to-edge distance);
* ``profile`` - max |z_a(x) - z_b(x)| of the upper surface (base corner to
  base corner, a single-valued z(x) here) over the common x range;
* ``height``, ``base_width`` - differences of the block height and of the
  extent at z = 0.

Writes DIR/refinement.csv, DIR/refinement.md and DIR/level_K/{outlines.csv,
summary.json} for each level.  Exit status 2 for an invalid key (one line
naming it, nothing written), 1 if a run fails.
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from analysis.fem import params as fp  # noqa: E402
from analysis.fem.geometry import outline_distance, profile_difference  # noqa: E402
from analysis.fem.results import write_outputs  # noqa: E402
from analysis.fem.solver import run_spreading  # noqa: E402
from engines.run.params import Param, ParamError, fail, parse  # noqa: E402

DEFAULT_LEVELS = ((6, 0.5), (12, 0.25), (24, 0.125))

# the study's own keys, then the FEM's (cells and dt_years come from levels)
TABLE = {p.name: p for p in (
    Param("out", str, "", "-", "output folder (required)", "choice"),
    Param("levels", str, ",".join(f"{c}:{dt:g}" for c, dt in DEFAULT_LEVELS), "-",
          "comma-separated cells:dt_years pairs, coarse to fine (at least two)", "choice"),
    Param("target", float, 0.01, "-", "wanted bound on the outline difference of the two finest "
          "levels, as a fraction of the height (reported, not enforced)", "choice (1 % of H)",
          lo=0, hi=1, lo_open=True, hi_open=True),
)}
TABLE.update({k: p for k, p in fp.TABLE.items() if k not in ("out", "cells", "dt_years")})


def parse_levels(s):
    """"6:0.5,12:0.25" -> ((6, 0.5), (12, 0.25)); raises ParamError."""
    out = []
    for item in str(s).split(","):
        item = item.strip()
        if not item:
            continue
        try:
            c, dt = item.split(":")
            out.append((int(c), float(dt)))
        except ValueError:
            raise ParamError("levels", f"expected cells:dt_years pairs, got {item!r}") from None
    if len(out) < 2:
        raise ParamError("levels", "needs at least two levels")
    for c, dt in out:
        try:
            fp.TABLE["cells"].check(c)
            fp.TABLE["dt_years"].check(dt)
        except ParamError as e:
            raise ParamError("levels", f"bad level {c}:{dt:g} ({e})") from None
    return tuple(out)


def hausdorff(P, Q, h):
    """Symmetric Hausdorff distance between closed polygons P and Q."""
    return outline_distance(P, Q, h)


def run_study(levels=DEFAULT_LEVELS, out_dir=None, verbose=True, **kw):
    """Run the levels; returns a list of row dicts (one per level)."""
    for k in ("cells", "dt_years"):
        if k in kw:
            raise ParamError(k, "set through levels=cells:dt_years")
    rows = []
    prev = None
    for k, (cells, dt) in enumerate(levels):
        t0 = time.perf_counter()
        res = run_spreading(cells=cells, dt_years=dt, **kw)
        wall = time.perf_counter() - t0
        s_end = res.snapshots[-1]
        H = s_end.height
        row = dict(level=k, cells=cells, dt_years=dt, n_steps=res.n_steps,
                   t_years=s_end.t_years, height_m=s_end.height,
                   base_width_m=s_end.base_width, area_m2=s_end.area,
                   rel_area_change=(s_end.area - fp.analytic_initial_area(res.params))
                   / fp.analytic_initial_area(res.params),
                   max_speed0_m_per_yr=res.velocity0["max_speed_m_per_yr"],
                   u_top0_m_per_yr=res.velocity0["u_top_centre_m_per_yr"][1],
                   newton_or_picard_iterations=int(sum(res.iterations)),
                   min_radius_ratio=s_end.min_radius_ratio, wall_s=wall)
        if prev is not None:
            P, Q = prev[1].outline, s_end.outline
            row.update(
                hausdorff_m=hausdorff(P, Q, H / 2000.0),
                profile_m=profile_difference(P, Q, H),
                height_diff_m=abs(prev[1].height - s_end.height),
                base_width_diff_m=abs(prev[1].base_width - s_end.base_width))
            for key in ("hausdorff", "profile", "height_diff", "base_width_diff"):
                row[key + "_frac"] = row[key + "_m"] / H
        else:
            for key in ("hausdorff", "profile", "height_diff", "base_width_diff"):
                row[key + "_m"] = float("nan")
                row[key + "_frac"] = float("nan")
        rows.append(row)
        prev = (res, s_end)
        if out_dir is not None:
            write_outputs(res, os.path.join(out_dir, f"level_{k}"))
        if verbose:
            extra = ("" if k == 0 else
                     f"  outline diff vs previous = {row['hausdorff_frac'] * 100:.3f} % of H")
            print(f"level {k}: cells={cells} dt={dt} yr  H={row['height_m']:.4f} m  "
                  f"base={row['base_width_m']:.4f} m  wall={wall:.1f} s{extra}", flush=True)
    return rows


COLUMNS = ["level", "cells", "dt_years", "n_steps", "height_m", "base_width_m",
           "rel_area_change", "max_speed0_m_per_yr", "u_top0_m_per_yr",
           "hausdorff_m", "hausdorff_frac", "profile_m", "profile_frac",
           "height_diff_m", "height_diff_frac", "base_width_diff_m", "base_width_diff_frac",
           "min_radius_ratio", "newton_or_picard_iterations", "wall_s"]


def write_tables(rows, out_dir, params, target):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "refinement.csv"), "w") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for r in rows:
            fh.write(",".join(f"{r[c]:.10g}" if isinstance(r[c], float) else str(r[c])
                              for c in COLUMNS) + "\n")
    finest = rows[-1]["hausdorff_frac"]
    verdict = "met" if finest < target else "NOT met"
    lines = [
        f"# Refinement study: Glen-law block spreading (t = {rows[-1]['t_years']:g} yr)",
        "",
        "Parameters: " + ", ".join(f"{k}={v}" for k, v in params.items()),
        "",
        "Differences are between a level and the previous (coarser) one, as a "
        "fraction of the finer level's block height.",
        "",
        "| level | cells | dt (yr) | steps | height (m) | base width (m) | area change "
        "| outline Hausdorff | vertical z(x) diff* | height | base width | min radius ratio | wall (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def pct(v):
        return "-" if v != v else f"{100 * v:.3f} %"

    for r in rows:
        lines.append(
            f"| {r['level']} | {r['cells']} | {r['dt_years']:g} | {r['n_steps']} "
            f"| {r['height_m']:.4f} | {r['base_width_m']:.4f} | {r['rel_area_change']:.2e} "
            f"| {pct(r['hausdorff_frac'])} | {pct(r['profile_frac'])} "
            f"| {pct(r['height_diff_frac'])} | {pct(r['base_width_diff_frac'])} "
            f"| {r['min_radius_ratio']:.3f} | {r['wall_s']:.1f} |")
    lines += ["", "*vertical difference of the upper surface z(x); on the steep flanks next "
                  "to the base corners a small normal offset is a large vertical one, so "
                  "this exceeds the Hausdorff (normal) distance.", "",
              f"Target: two finest levels differ by < {100 * target:g} % of the height "
                  f"(outline Hausdorff distance): {verdict} ({pct(finest)}).", ""]
    with open(os.path.join(out_dir, "refinement.md"), "w") as fh:
        fh.write("\n".join(lines))
    with open(os.path.join(out_dir, "refinement.json"), "w") as fh:
        json.dump(dict(params=params, target=target, verdict=verdict, rows=rows), fh,
                  indent=2)
    return verdict


def main(argv=None):
    try:
        vals, given = parse(TABLE, argv)
        if "out" not in given:
            raise ParamError("out", "missing: give out=DIR")
        out = vals.pop("out")
        levels = parse_levels(vals.pop("levels"))
        target = vals.pop("target")
        kw = {k: vals[k] for k in given if k in vals}
        for c, dt in levels:
            fp.validate_params(cells=c, dt_years=dt, **kw)
    except ParamError as e:
        fail(e)
    t0 = time.perf_counter()
    try:
        rows = run_study(levels, out_dir=out, **kw)
    except RuntimeError as e:
        print(f"stokes_refinement: run failed: {e}", file=sys.stderr)
        return 1
    params = dict(kw, levels=[f"{c}:{dt}" for c, dt in levels])
    verdict = write_tables(rows, out, params, target)
    print(open(os.path.join(out, "refinement.md")).read())
    print(f"total wall time {time.perf_counter() - t0:.1f} s; target {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
