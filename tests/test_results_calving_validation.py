"""The README's bullet on the checks of calving.py's default cell quotes report/calving_validation.json, the page
make calving-validation writes: a rerun that moves a number fails here until the README says what moved."""
import json
import os

from conftest import ROOT


def bullet():
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    start = text.index("*Checked on what its choice never saw*")
    return text[start:text.index("\n      - ", start)].replace("−", "-")


def test_readme_quotes_the_validation_page():
    doc = json.load(open(os.path.join(ROOT, "report", "calving_validation.json")))
    runs = [r for r in doc["runs"] if "a = " not in r["change"]]          # a = 1 m
    held = sorted((r for r in runs if r["eps_c"] == 1.5e-4 and "settled" not in r["change"]), key=lambda r: r["seed"])
    settled = [r for r in runs if "settled" in r["change"]]
    strong = [r for r in runs if r["eps_c"] == 3e-4]
    mid = sorted((r for r in runs if r["eps_c"] == 2e-4), key=lambda r: r["seed"])
    edge = sorted((r for r in runs if r["eps_c"] == 1.75e-4), key=lambda r: r["seed"])
    assert [r["seed"] for r in held] == list(range(4, 10)) and len(settled) == len(strong) == len(mid) == len(edge) == 3, \
        "the page is missing runs of data/calving_validation.table"
    s = bullet()
    meet = lambda rs: sum(all(r["criteria"].values()) for r in rs)  # noqa: E731
    letters = lambda rs: " ".join(r["classes"][-1][1][0].upper() for r in rs)  # noqa: E731
    late = next(c for c in doc["cells"] if c["eps_c"] == 1.5e-4 and "settled" not in c["change"]
                and "a = " not in c["change"])["pooled"]["late"]
    quoted = [f"{meet(held)} of 6", "classes " + letters(held),
              ", ".join(str(r["bonds_broken"]) for r in sorted(strong, key=lambda r: r["seed"])) + " bonds",
              ", ".join(str(r["bonds_broken"]) for r in sorted(settled, key=lambda r: r["seed"])) + " bonds",
              f"{late['tau']:.2f} ± {late['tau_err']:.2f}", f"p = {late['lr_p']:.3f}",
              "2e-4 " + letters(mid), "1.75e-4 " + letters(edge), f"{meet(edge)} of 3 meet"]
    missing = [q for q in quoted if q not in s]
    assert not missing, f"README's validation bullet does not quote report/calving_validation.json: {missing}\n{s}"
