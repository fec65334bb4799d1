"""The README's speed bullet quotes report/bench.md, the page make bench writes: a rerun of the bench that moves
a ratio or a share fails here until the README says what it measured."""
import os
import re

from conftest import ROOT


def bench_rows():
    """{case: (median ratio, {share name: percent})} from report/bench.md's table."""
    rows = {}
    for line in open(os.path.join(ROOT, "report", "bench.md"), encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 6 or not re.match(r"^\d", cells[2]):
            continue
        shares = {m.group(1): int(m.group(2)) for m in re.finditer(r"(\w+) (\d+) %", cells[5])}
        shares["stock"] = int(cells[4].rstrip(" %"))
        rows[cells[0]] = (float(cells[2].split()[0]), shares)
    return rows


def speed_bullet():
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    start = text.index("- **Speed**")
    return text[start:text.index("\n- **", start + 1)]


def test_readme_speed_bullet_quotes_the_bench_page():
    rows, s = bench_rows(), speed_bullet()
    full = rows["calving (defaults: the full model)"]
    water = rows["calving (water only: YADE's rule, local damping)"]
    blocks = [r for case, r in rows.items() if case.startswith("block ")]
    ratios = [r[0] for r in blocks]
    records = [r[1].get("records", 0) for r in blocks]
    quoted = [
        f"{rows['glen_creep 2D (creep)'][0]:.2f}× (Glen 2D)",
        f"{rows['spreading (creep, flips)'][0]:.2f}× (spreading)",
        f"{rows['slope (creep)'][0]:.2f}× (slope)",
        f"full model, costs {full[0]:.2f}×",
        f"HiDEM's fracture pass takes {full[1]['bending_fracture']} %",
        f"the dashpot {full[1]['dashpot']} %",
        f"local damping instead, {water[0]:.2f}×",
        f"cost {min(ratios):.2f}–{max(ratios):.2f}×",
        f"{min(records)}–{max(records)} % of it their",
    ]
    flat = s.replace("\n  ", " ")                  # the bullet's lines joined
    missing = [q for q in quoted if q not in flat]
    assert len(rows) >= 10 and not missing, f"README's speed bullet does not quote report/bench.md: {missing}\n{s}"
