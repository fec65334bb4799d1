"""The README's bullets on the full model (issue 16) quote report/full_model.json, the page make full-model writes:
a rerun that moves a number fails here until the README says what moved."""
import json
import os
import re

from conftest import ROOT


def section():
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    start = text.index("*It is only the calving scene's model so far.*")
    return text[start:text.index("The creep, water and slope scenes keep their own defaults", start)]


def test_readme_quotes_the_full_model_page():
    res = json.load(open(os.path.join(ROOT, "report", "full_model.json")))["results"]
    d, f = res["defaults"], res["full"]
    s = section().replace("−", "-")
    quoted = [
        f"{f['creep_c']['full']:.2f}", f"{f['creep_c']['deviatoric']:.2f}",
        f"{d['creep_c']['full']:.2f}", f"{d['creep_c']['deviatoric']:.2f}",
        f"{100 * f['draft_rel']:+.2f} %".replace("+", ""),
        f"{abs(100 * f['eps_fail_rel']):.0f} % below",
        f"{f['glen']['n']:.2f} ± {f['glen']['n_err']:.2f}",
        f"{100 * f['glen']['A_rel']:.1f} %",
        f"{f['fig4']['7']['height_diff_pct']:.1f} % high", f"{f['fig4']['7']['width_diff_pct']:+.1f} % wide",
        f"{d['fig4']['7']['height_diff_pct']:.1f} % and {d['fig4']['7']['width_diff_pct']:.1f} %",
        f"{f['fig4_wall_s'] / d['fig4_wall_s']:.1f}× on Fig. 4",
        f"{f['glen']['wall_s'] / d['glen']['wall_s']:.1f}× on the Glen",
    ]
    missing = [q for q in quoted if q not in s]
    assert not missing, f"README's full-model bullets do not quote report/full_model.json: {missing}\n{s}"
    assert re.search(r"modulus is -?\d", s)
