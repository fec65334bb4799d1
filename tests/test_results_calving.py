"""The results page's rows for the calving disorder and eps_c studies (analysis/results_page.py): every
cell of the study's json, grouped by strengths, geometry and eps_c, each damping's seeds as their class
at the last snapshot in seed order; a study without its json is left out, never guessed."""
import json

from analysis import results_page as RP


def run(change, damping, eps, seed, last, calving_at_any=False):
    return {"name": f"{change}-{damping}-{seed}", "change": change, "damping": damping, "eps_c": eps, "seed": seed,
            "classes": [[0.0, "arrest"], [20.0, last]], "calving_at_any": calving_at_any}


def test_disorder_row_lists_each_cell_in_seed_order(tmp_path):
    runs = [run("strengths Weibull m = 3", "D=0.12", 1e-4, 2, "partial"),
            run("strengths Weibull m = 3", "D=0.12", 1e-4, 1, "grinding"),
            run("strengths Weibull m = 3", "D=0.1", 1e-4, 1, "grinding"),
            run("none (paper)", "D=0.12", 1e-4, 1, "arrest"),
            run("bed drop 6 m, 10 m deeper, strengths Weibull m = 1.5", "D=0.258 (from C')", 1e-4, 1, "calving", True)]
    (tmp_path / "calving_disorder.json").write_text(json.dumps({"runs": runs}))
    md, status = RP.calving_changes(str(tmp_path), "calving_disorder")
    head = status[0][1].split("; ")
    assert head[0].startswith("class at the end per seed")
    assert head[0].endswith("Weibull m = 1.5, bed drop, ε_c 1e-4: D=0.258 (from C') C")
    assert "Weibull m = 3, paper geometry, ε_c 1e-4: D=0.1 G, D=0.12 GP" in head
    assert "equal strengths, paper geometry, ε_c 1e-4: D=0.12 A" in head
    assert status[0][3] == "1 of 5 runs calve at some snapshot"
    assert "Table: `report/calving_disorder.md`" in md


def test_strength_row_names_the_particle_size(tmp_path):
    runs = [run("bed drop 6 m, 10 m deeper, a = 0.5 m", "dashpot C'=100000", 3e-4, 1, "arrest"),
            run("bed drop 6 m, 10 m deeper", "D=0.258 (from C')", 3e-4, 1, "partial"),
            run("bed drop 6 m, 10 m deeper", "D=0.258 (from C')", 1.5e-4, 1, "arrest"),
            run("bed drop 6 m, 10 m deeper", "D=0.258 (from C')", 1e-4, 1, "calving", True),
            run("water 10 m deep", "D=0.258 (from C')", 2e-4, 2, "partial")]
    (tmp_path / "calving_strength.json").write_text(json.dumps({"runs": runs}))
    _, status = RP.calving_changes(str(tmp_path), "calving_strength")
    head = status[0][1]
    assert "equal strengths, bed drop, a = 0.5 m, ε_c 3e-4: dashpot C'=100000 A" in head
    assert "equal strengths, bed drop, a = 1 m, ε_c 3e-4: D=0.258 (from C') P" in head
    assert "equal strengths, paper geometry, water 10 m deep, a = 1 m, ε_c 2e-4: D=0.258 (from C') P" in head
    # 1.5e-4 is its own cell, not rounded into 1e-4 or 2e-4
    assert "a = 1 m, ε_c 1.5e-4: D=0.258 (from C') A;" in head
    assert "a = 1 m, ε_c 1e-4: D=0.258 (from C') C;" in head


def test_missing_study_is_not_guessed(tmp_path):
    assert RP.calving_changes(str(tmp_path), "calving_strength") is None


def test_overhang_row_names_the_overhang_and_counts_the_criteria(tmp_path):
    six = ["first crack ≤ 1 s", "duration 10-20 s", "≥ 5 bergs, ≥ 20 %", "singles ≤ 20 %", "τ early in 1.5 ± 0.3",
           "τ late in 1.5 ± 0.3"]
    def crit(k):                     # the first k criteria met
        return {c: i < k for i, c in enumerate(six)}
    runs = [dict(run("bed drop 15 m, 10 m deeper", "D=0.258 (from C')", 3e-4, 2, "calving", True), criteria=crit(4)),
            dict(run("bed drop 15 m, 10 m deeper", "D=0.258 (from C')", 3e-4, 1, "partial"), criteria=crit(2)),
            dict(run("bed drop 15 m, 10 m deeper, settled (fracture from 10 s)", "D=0.258 (from C')", 3e-4, 1,
                     "arrest"), criteria=crit(1)),
            dict(run("bed drop 12 m, 10 m deeper, a = 0.5 m", "D=0.258", 2e-4, 1, "calving", True), criteria=crit(6)),
            dict(run("bed drop 15 m, 10 m deeper, block 60 m long", "D=0.258 (from C')", 3e-4, 1, "arrest"),
                 criteria=crit(0)),
            dict(run("bed drop 15 m, 10 m deeper, contacts × 0.3, block 60 m long", "D=0.258 (from C')", 3e-4, 1,
                     "partial"), criteria=crit(3))]
    (tmp_path / "calving_overhang.json").write_text(json.dumps({"runs": runs}))
    _, status = RP.calving_changes(str(tmp_path), "calving_overhang")
    head = status[0][1].split("; ")
    assert head[0].endswith("overhang 12 m, a = 0.5 m, ε_c 2e-4: C (6 of 6 criteria)")
    assert "overhang 15 m, ε_c 3e-4: PC (2/4 of 6 criteria)" in head
    assert "overhang 15 m, settled (fracture from 10 s), ε_c 3e-4: A (1 of 6 criteria)" in head
    assert "overhang 15 m, block 60 m long, ε_c 3e-4: A (0 of 6 criteria)" in head
    assert "overhang 15 m, contacts × 0.3, block 60 m long, ε_c 3e-4: P (3 of 6 criteria)" in head   # its own cell
    assert status[0][3] == "2 of 6 runs calve at some snapshot, 1 meet every criterion"


def test_full_model_table_keeps_only_the_issues_model_and_lands_inside_its_list_item(tmp_path):
    """The README's full-model table: only HiDEM's rule under the dashpot, one row per cell with its seeds'
    classes, bonds broken where every seed arrests, seeds meeting all six and the pooled fits as calving_changes
    wrote them; the block keeps the indentation of its marker and the text around it."""
    six = ["first crack ≤ 1 s", "duration 10-20 s", "≥ 5 bergs, ≥ 20 %", "singles ≤ 20 %", "τ early in 1.5 ± 0.3",
           "τ late in 1.5 ± 0.3"]
    rule = "bed drop 15 m, 10 m deeper, block 60 m long, HiDEM's rule (stretch + 0.05 m × bending, no shear)"
    por = rule.replace("long, ", "long, porosity 0.1, ")
    d = "dashpot C'=100000"
    runs = [dict(run(rule, d, 1e-4, 2, "calving", True), criteria={c: True for c in six}, bonds_broken=900),
            dict(run(rule, d, 1e-4, 1, "partial"), criteria={c: c != six[2] for c in six}, bonds_broken=700),
            dict(run(rule, d, 3e-4, 1, "arrest"), criteria={c: False for c in six}, bonds_broken=8),
            dict(run(rule, d, 3e-4, 2, "arrest"), criteria={c: False for c in six}, bonds_broken=0),
            dict(run(por, d, 1e-4, 1, "calving", True), criteria={c: True for c in six}, bonds_broken=1000),
            dict(run(rule, "D=0.258 (from C')", 1e-4, 1, "calving", True), criteria={c: True for c in six})]
    fit = {"n": 79, "tau": 1.2, "tau_err": 0.1, "lr_p": 0.01}
    cells = [{"change": rule, "damping": d, "eps_c": 1e-4, "seeds": [2, 1],
              "pooled": {"early": fit, "mid": fit, "late": dict(fit, n=263, tau=1.5, tau_err=0.08)}},
             {"change": rule, "damping": d, "eps_c": 3e-4, "seeds": [1, 2],
              "pooled": {s: {"n": 0, "tau": None, "tau_err": None, "lr_p": None} for s in ("early", "mid", "late")}}]
    (tmp_path / "calving_overhang.json").write_text(json.dumps({"runs": runs, "cells": cells}))
    rows = RP.full_model_rows(str(tmp_path))
    assert rows == [["1e-4", "2", "PC", "1", "1.20 ± 0.10 (79) / 1.50 ± 0.08 (263)"],
                    ["1e-4, porosity 0.1", "1", "C", "1", "– / –"],
                    ["3e-4", "2", "AA (8, 0 bonds)", "0", "– (0) / – (0)"]]
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- status:begin -->\nold\n<!-- status:end -->\n- item:\n\n  <!-- calving-model:begin -->\n"
                      "  | old |\n  <!-- calving-model:end -->\n\n  after\n")
    tables = RP.readme_tables(str(tmp_path))
    assert list(tables) == [(RP.MODEL_BEGIN, RP.MODEL_END)]        # no cell of the eps_c table: no block for it
    RP.update_readme(str(readme), "<!-- status:begin -->\nnew\n<!-- status:end -->", tables)
    text = readme.read_text()
    assert "old" not in text and "new" in text and text.endswith("\n\n  after\n")
    body = text[text.index("  <!-- calving-model:begin -->"):text.index("<!-- calving-model:end -->")]
    assert all(x == "" or x.startswith("  ") for x in body.split("\n")[:-1])
    assert "  | 3e-4 | 2 | AA (8, 0 bonds) | 0 | – (0) / – (0) |" in body
    assert RP.full_model_rows(str(tmp_path / "none")) is None


def test_eps_table_counts_the_seeds_that_crack_in_the_60_m_cell_only(tmp_path):
    cell, d = RP.EPS_CELL, RP.EPS_DAMPING
    runs = [dict(run(cell, d, 3e-4, 1, "arrest"), bonds_broken=0), dict(run(cell, d, 3e-4, 2, "partial"), bonds_broken=40),
            dict(run(cell, d, 2e-4, 1, "calving", True), bonds_broken=900, criteria={"a": True, "b": True}),
            dict(run(cell + ", porosity 0.1", d, 2e-4, 1, "calving", True), bonds_broken=900),
            dict(run(cell, "dashpot C'=100000", 2e-4, 1, "calving", True), bonds_broken=900)]
    (tmp_path / "calving_overhang.json").write_text(json.dumps({"runs": runs}))
    assert RP.eps_rows(str(tmp_path)) == [["2e-4", "1/1", "1/1", "– / –"], ["3e-4", "1/2", "0/2", "– / –"]]
    runs[0].pop("bonds_broken")
    (tmp_path / "calving_overhang.json").write_text(json.dumps({"runs": runs}))
    assert RP.eps_rows(str(tmp_path))[1][1] == "–"          # never guessed from a page without the count
