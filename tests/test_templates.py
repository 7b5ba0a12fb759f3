"""The templates at the top level of the repository (issue 26, item 6): ``templates/cases`` (the case
templates of ``designcalc new``) and ``templates/report`` (the report templates), found from the
source tree and carried by the wheel as ``designcalc/templates`` (pyproject.toml; the wheel itself
is checked by scripts/wheel-smoke.sh, which installs it outside the source tree and runs ``new``
and ``report`` from there)."""

import tomllib
from pathlib import Path

from designcalc.files.templates import ROOTS, template_dir

ROOT = Path(__file__).resolve().parents[1]


def test_templates_live_at_the_top_level_next_to_the_package_and_the_cases():
    assert template_dir("cases") == ROOT / "templates" / "cases"
    assert template_dir("report") == ROOT / "templates" / "report"
    assert {p.name for p in template_dir("cases").glob("*.toml")} >= {"sdof-step.toml", "chain.toml",
                                                                       "runup-sdof.toml", "rig-sizing.toml"}
    assert (template_dir("report") / "report.html.j2").is_file()
    # none left inside the package: the installed wheel's place would shadow the source tree
    assert not ROOTS[0].exists() and not (ROOT / "designcalc" / "cli" / "templates").exists()
    assert not (ROOT / "designcalc" / "report" / "templates").exists()


def test_the_wheel_carries_every_package_and_the_templates():
    """pyproject.toml lists the packages explicitly (a find directive cannot add the top-level
    templates/ as designcalc.templates): every package directory of designcalc is listed, and
    every template file is package data of designcalc.templates."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    packages = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "designcalc").rglob("__init__.py")}
    assert set(config["packages"]) == packages | {"designcalc.templates"}
    assert config["package-dir"] == {"designcalc.templates": "templates"}
    patterns = config["package-data"]["designcalc.templates"]
    files = {p.relative_to(ROOT / "templates") for p in (ROOT / "templates").rglob("*") if p.is_file()}
    assert files and all(any(f.match(pattern) for pattern in patterns) for f in files), (files, patterns)
