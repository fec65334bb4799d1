r"""Fig. 4's block under changed creep settings against the same FEM (no YADE import).

    /usr/bin/python3 analysis/fig4_variants.py md=report/fig4_variants.md base=runs/fig4 RUN_DIR ...

``base`` and each RUN_DIR hold ``fig4_compare.csv`` (analysis/spreading_compare.py, its ``out``
folder) and a ``particles/`` or run folder beside it with the manifest.  One table: for each run
and each output time the height, base width and area error against the FEM, the run's creep
settings and its wall time.  Bad arguments: one line naming the parameter, exit 2.
"""
import os
import sys

import pandas as pd

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, as_argument, parse_command_line, write_page  # noqa: E402
from engines.run import params  # noqa: E402

PARAMS = {
    "md": params.Param("md", str, "", "-", "markdown report (empty: printed only)", "choice"),
    "base": params.Param("base", str, "", "-", "the Fig. 4 comparison folder of the default run (make fig4)",
                         "choice"),
}
SETTINGS = ("a", "E", "A", "melt_energy", "relax_volume", "relax_flip")


def load(folder):
    """(name, settings dict, wall_s, comparison rows) of one comparison folder."""
    csv = os.path.join(folder, "fig4_compare.csv")
    if not os.path.exists(csv):
        raise params.ParamError("RUN_DIR", f"{folder} has no fig4_compare.csv (run analysis/spreading_compare.py)")
    man = next((os.path.join(folder, d, "manifest.json") for d in ("particles", ".")
                if os.path.exists(os.path.join(folder, d, "manifest.json"))), None)
    if man is None:
        raise params.ParamError("RUN_DIR", f"{folder} has no particles/manifest.json")
    rf = RunFolder(os.path.dirname(man))
    st = rf.require_params(*SETTINGS)
    st["damping"] = rf.info.get("local_damping", rf.params.get("local_damping"))
    return os.path.basename(os.path.normpath(folder)), st, rf.manifest.get("wall_s"), rf.status, pd.read_csv(csv)


def damping(d):
    return "–" if d is None else f"{float(d):.3g}"


def report(entries):
    out = ["| run | a (m) | E (Pa) | A (Pa⁻³ s⁻¹) | melt energy | volume rule | flips | local damping | status | wall (s) "
           "| t (yr) | height | base width | area between / block area |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, st, wall, status, df in entries:
        for _, r in df.iterrows():
            out.append(f"| {name} | {st['a']:g} | {st['E']:.2g} | {st['A']:.3g} | {st['melt_energy']} | "
                       f"{st['relax_volume']} | {st['relax_flip']:g} | {damping(st['damping'])} | "
                       f"{status} | {wall:.0f} | {r['t_years']:g} | {r['height_diff_pct']:+.1f} % | "
                       f"{r['width_diff_pct']:+.1f} % | {100 * r['area_error']:.1f} % |")
    return "\n".join(out)


def main(argv):
    try:
        dirs, opts = parse_command_line(argv, PARAMS, "fig4 comparison folder")
        with as_argument("RUN_DIR"):
            entries = ([load(opts["base"])] if opts["base"] else []) + [load(d) for d in dirs]
    except params.ParamError as e:
        params.fail(e)
    text = report(entries)
    print(text)
    if opts["md"]:
        head = ("# Fig. 4's block under changed creep settings (`make fig4-variants`)\n\n"
                "Each run is `yade_scripts/spreading.py` with the settings shown (`data/fig4_variants.table`; the "
                "first row is `make fig4`'s run, at `spreading.py`'s defaults), compared with the same full-Stokes "
                "FEM by "
                "`analysis/spreading_compare.py`: height and base width relative to the FEM's, and the area "
                "between the two outlines over the block's area.\n\n")
        write_page(opts["md"], head, text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
