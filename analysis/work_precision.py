"""Work-precision analysis of a report's runs (no YADE): recommendations, fitted orders,
plots, CSV rows and report.md.

A row is one run of one verification: ``knob`` (``"base"`` for the base case), ``value``
(the knob's value as text), ``words``, ``error`` (signed relative error against the
outside reference, None where no headline number came out), ``abs_error``, ``sigma``
(its 1-sigma statistical uncertainty or None), ``wall_s`` (the run's wall time), and
bookkeeping (``exit``, ``status``, ``dt``, ``dt_over_limit``, ``steps``, ``particles``,
``message``).  A verification ``ver`` needs ``name``, ``title``, ``scene``, ``reference``
and ``knobs`` (each with ``name`` and ``base``, the base case's value).

yade_scripts/studies/report.py runs the sweeps; docs/report_method.md explains the method.
"""
import csv
import math
import os

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METHOD = os.path.join(ROOT, "docs", "report_method.md")
TARGETS = (0.01, 0.05, 0.20)
ERR_FLOOR = 1e-6          # errors below this are drawn at this value on the log axis

COLS = ["verification", "knob", "value", "words", "exit", "status", "wall_s", "dt", "dt_over_limit", "steps",
        "particles", "error", "abs_error", "sigma", "message"]


# ------------------------------------------------------------------ maths
def conservative_error(row):
    """|error| plus its 1-sigma uncertainty where the scene reports one (None if no error)."""
    if row.get("abs_error") in (None, ""):
        return None
    e = float(row["abs_error"])
    s = row.get("sigma")
    if s not in (None, "") and math.isfinite(float(s)):
        e += abs(float(s))
    return e


def recommend(rows, targets=TARGETS):
    """For each target error: the cheapest measured row (least wall time) whose conservative error is
    within it, or None ("not reached")."""
    out = {}
    ok = [r for r in rows if conservative_error(r) is not None and r.get("wall_s") not in (None, "")]
    for t in targets:
        cand = [r for r in ok if conservative_error(r) <= t]
        out[t] = min(cand, key=lambda r: float(r["wall_s"])) if cand else None
    return out


def sweep(rows, knob, base_value):
    """(value, row) of every run of ``knob`` with an error, the base case at ``base_value``
    included, ordered by value."""
    pts = [(float(r["value"]), r) for r in rows if r["knob"] == knob and r["abs_error"] is not None]
    pts += [(float(base_value), r) for r in rows if r["knob"] == "base" and r["abs_error"] is not None]
    return sorted(pts, key=lambda p: p[0])


def curves(ver, rows):
    """The work-precision curves of a verification: {knob: [(wall_s, |error| floored at ERR_FLOOR,
    value, row), ...]} along each knob's sweep (base case included), in order of value."""
    bval = {k.name: k.base for k in ver.knobs}
    out = {}
    for r in rows:
        kn = r["knob"]
        if kn == "base" or kn in out or kn not in bval:
            continue
        out[kn] = [(float(row["wall_s"]), max(ERR_FLOOR, row["abs_error"]), v, row)
                   for v, row in sweep(rows, kn, bval[kn])]
    return out


def order(points):
    """Least-squares slope p of log y against log x for (x, y) pairs with x, y > 0: y ~ x^p.
    None with fewer than two distinct usable x."""
    pts = [(math.log(x), math.log(y)) for x, y in points if x > 0 and y > 0]
    if len({x for x, _ in pts}) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


# ------------------------------------------------------------------ files
def read_csv(path):
    """Rows written by write_csv, with numbers back as numbers (empty = None)."""
    num = ("wall_s", "dt", "dt_over_limit", "error", "abs_error", "sigma")
    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            for k in num:
                r[k] = float(r[k]) if r.get(k) not in (None, "") else None
            for k in ("exit", "steps", "particles"):
                r[k] = int(float(r[k])) if r.get(k) not in (None, "") else None
            rows.append(r)
    return rows


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def plot(path, ver, rows):
    """Error (log y) against wall time (log x), one curve per knob, the base case as a star."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for i, (kn, pts) in enumerate(curves(ver, rows).items()):
        if not pts:
            continue
        ln, = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=f"C{i}", label=kn, ms=5)
        for x, y, val, r in pts:
            if r["knob"] == "base":
                continue
            ax.annotate(f"{val:g}", (x, y), fontsize=7, color=ln.get_color(), xytext=(3, 3),
                        textcoords="offset points")
            if r.get("sigma") not in (None, ""):
                ax.errorbar([x], [y], yerr=[[0], [abs(r["sigma"])]], color=ln.get_color(), capsize=2, lw=0.8)
    for b in rows:
        if b["knob"] == "base" and b["abs_error"] is not None:
            ax.plot([float(b["wall_s"])], [max(ERR_FLOOR, b["abs_error"])], "k*", ms=13, zorder=5, label="base case")
    for t in TARGETS:
        ax.axhline(t, color="0.6", ls=":", lw=0.8)
        ax.text(0.0, t, f" {100 * t:g} %", transform=ax.get_yaxis_transform(), fontsize=7, color="0.4", va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run (s, one process)")
    ax.set_ylabel("|relative error| against the reference")
    ax.set_title(ver.title, fontsize=10)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------ report.md
def fmt_err(r):
    if r.get("error") is None:
        return "–"
    s = f"{100 * r['error']:+.2f} %"
    if r.get("sigma") not in (None, ""):
        s += f" ± {100 * abs(r['sigma']):.2f}"
    return s


def setting_text(r, base_words):
    if r["knob"] == "base":
        return "base case"
    diff = [w for w in r["words"].split() if w not in base_words]
    return f"{r['knob']} = {r['value']} (`{' '.join(diff)}`)"


def notes_for(ver, rows):
    """Observations computed from the rows: failed runs, errors far above the base case's,
    refinements that do not reduce the error, the fitted orders, thread counts."""
    out = []
    base = [r for r in rows if r["knob"] == "base"]
    if not base or base[0]["abs_error"] is None:
        return out
    b = base[0]
    bv = {k.name: k.base for k in ver.knobs}
    for kn in dict.fromkeys(r["knob"] for r in rows if r["knob"] not in ("base", "threads")):
        if kn not in bv:
            continue
        for r in rows:
            if r["knob"] == kn and r["abs_error"] is None:
                out.append(f"{kn} = {float(r['value']):g}: no error measured ({r['status']}, exit {r['exit']}: "
                           f"{r['message'][:100]})")
        good = sweep(rows, kn, bv[kn])
        if len(good) < 3:
            continue
        for v, r in good:
            if r["abs_error"] > max(5 * b["abs_error"], 0.01) and r is not b:
                out.append(f"{kn} = {v:g}: error {100 * r['error']:+.3g} %, "
                           f"{r['abs_error'] / max(b['abs_error'], ERR_FLOOR):.0f}"
                           f" times the base case's ({100 * b['error']:+.3g} %)")
        # along the sweep towards its dearer end (single wall times are noisy)
        by_cost = good if float(good[-1][1]["wall_s"]) >= float(good[0][1]["wall_s"]) else good[::-1]
        rises = [(v0, v1) for (v0, r0), (v1, r1) in zip(by_cost, by_cost[1:])
                 if r1["abs_error"] > 1.5 * r0["abs_error"] and r1["abs_error"] > 0.002]
        if rises:
            more = len(rises) - 1
            out.append(f"{kn}: the error does not fall monotonically with refinement: it grows from "
                       f"{rises[0][0]:g} to the finer/dearer {rises[0][1]:g}"
                       + (f" (and {more} more such step{'s' if more > 1 else ''})" if more else ""))
        errs = [r["abs_error"] for _, r in good]
        cheap, dear = by_cost[0], by_cost[-1]
        spread = max(errs) / max(min(errs), ERR_FLOOR)
        if dear[1]["abs_error"] >= 0.8 * cheap[1]["abs_error"]:
            out.append(f"{kn}: the most expensive setting ({dear[0]:g}) is not more accurate than the cheapest "
                       f"({cheap[0]:g}): {100 * dear[1]['abs_error']:.2g} % vs {100 * cheap[1]['abs_error']:.2g} %"
                       + (" (within a factor 2 across the sweep: this knob does not control the error here)"
                          if spread < 2 else ""))
        p = order([(v, r["abs_error"]) for v, r in good])
        q = order([(float(r["wall_s"]), r["abs_error"]) for _, r in good])
        if p is not None and q is not None:
            out.append(f"{kn}: fitted |error| ~ value^{p:.2g} and ~ wall^{q:.2g} over the sweep")
    for r in rows:
        if r["knob"] == "threads" and r["abs_error"] is not None:
            same = r["error"] == b["error"]
            out.append(f"threads = {r['value']}: wall {float(r['wall_s']):.1f} s vs {float(b['wall_s']):.1f} s on "
                       f"one thread ({float(r['wall_s']) / float(b['wall_s']):.1f}x); error "
                       + ("bitwise identical" if same else
                          f"not identical (differs by {abs(r['error'] - b['error']):.2g}: multi-threaded runs are "
                          "not deterministic)"))
    return out


def provenance(measured, names, rev, jobs):
    """Group the entries ``names`` by the (git revision, jobs) they were measured with;
    entries without a record take the report's own ``rev`` and ``jobs``."""
    groups = {}
    for n in names:
        e = (measured or {}).get(n, {})
        groups.setdefault((e.get("rev", rev), e.get("jobs", jobs)), []).append(n)
    return groups


def at_a_time(jobs):
    return f"{jobs} run{'s' if (jobs or 1) > 1 else ''} at a time"


def write_markdown(path, results, total_s, quick, jobs, rev=None, measured=None):
    """report.md from ``results`` [(ver, rows, note)]: the header (time, provenance), the
    recommended settings and one section per verification (plot, table, observations)."""
    groups = provenance(measured, [v.name for v, rows, _ in results if rows], rev, jobs)
    if len(groups) > 1:
        # a partial rerun (only=...): say which entries were measured when
        how = "; ".join(f"{', '.join(ns)}: git {r}, {at_a_time(j)}" for (r, j), ns in groups.items())
        runs_text, rev = f"entries measured in more than one run ({how}). ", None
    else:
        (rev, j), = groups or {(rev, jobs): []}
        runs_text = f"{at_a_time(j)} on this machine. "
    here = os.path.dirname(os.path.abspath(path))
    inside = os.path.commonpath([here, ROOT]) == ROOT
    method = os.path.relpath(METHOD, here) if inside else METHOD     # relative within the checkout
    L = ["# Error against run time", "",
         f"Generated by `make report` (yade_scripts/studies/report.py)"
         f"{' in quick mode (quick=1: a smoke run)' if quick else ''}; "
         f"{total_s / 60:.1f} min of sweeps in all, " + runs_text
         + f"Method, reading and caveats: [report_method.md]({method})."
         + (f" Code: git {rev}." if rev else ""), "",
         "## Recommended settings", "",
         "The cheapest measured setting whose |error| (plus its 1-sigma uncertainty where the scene reports one) "
         "is within the target; \"not reached\": no measured run met it.", "",
         "| verification | target | setting | error | wall (s) |", "|---|---|---|---|---|"]
    for ver, rows, note in results:
        if not rows or all(r["abs_error"] is None for r in rows):
            L.append(f"| {ver.name} | – | {note.split('.')[0]} | – | – |")
            continue
        rec = recommend(rows)
        bw = set(rows[0]["words"].split())
        for t in TARGETS:
            r = rec[t]
            if r is None:
                L.append(f"| {ver.name} | {100 * t:g} % | not reached | – | – |")
            else:
                L.append(f"| {ver.name} | {100 * t:g} % | {setting_text(r, bw)} | {fmt_err(r)} | "
                         f"{float(r['wall_s']):.1f} |")
    L.append("")
    for ver, rows, note in results:
        L += [f"## {ver.title}", "", f"Scene `yade_scripts/{ver.scene}.py`; reference: {ver.reference}.", ""]
        if not rows or all(r["abs_error"] is None for r in rows):
            L += [f"**{note}**", ""]
            continue
        L += [f"Base case: `{rows[0]['words']}`." + (f" {note}" if note else ""), "",
              f"![{ver.name}](report_{ver.name}.png)", "", f"Data: [report_{ver.name}.csv](report_{ver.name}.csv)", "",
              "| knob | value | error | dt/limit | steps | particles | wall (s) |", "|---|---|---|---|---|---|---|"]
        for r in rows:
            d = f"{r['dt_over_limit']:.2f}" if r.get("dt_over_limit") else "–"
            val = "(base)" if r["knob"] == "base" else r["value"]
            err = fmt_err(r) if r["abs_error"] is not None else f"– ({r['status']}: {r['message'][:60]})"
            L.append(f"| {r['knob']} | {val} | {err} | {d} | {r['steps'] or '–'} | {r['particles'] or '–'} | "
                     f"{float(r['wall_s']):.1f} |")
        obs = notes_for(ver, rows)
        if obs:
            L += ["", "Observations (computed from the table):", ""] + [f"- {o}" for o in obs]
        L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
