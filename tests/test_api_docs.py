"""The examples of docs/api.md run and print what the page says (doctest, from the repository root),
and the page covers every verb of the command line from Python."""

import doctest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_api_page_examples(monkeypatch):
    monkeypatch.chdir(ROOT)
    failures, tried = doctest.testfile(str(ROOT / "docs" / "api.md"), module_relative=False,
                                       optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried > 15 and failures == 0


#: every verb of the command line, and the Python call docs/api.md must show running for it
VERBS = {"simulate": "designcalc.run(case", "size": "designcalc.run(designcalc.load_case(\"cases/krak2016-rig.toml\"))",
         "modal": "designcalc.run(case, \"modal\")", "runup": "designcalc.load_case(\"cases/li2015-fig7-th005.toml\")",
         "sweep": ">>> s = run_sweep(", "uncertainty": ">>> u = run_uncertainty(", "fit": ">>> fitted = fit_file(",
         "diagnose": ">>> d = diagnose_case(", "damper fit": ">>> loop = fit_loop_file(",
         "report": "write_report(bundle", "the results bundle": ">>> bundle = designcalc.run_all("}


def test_api_page_covers_every_verb():
    from designcalc.cli import _register_verbs, app

    _register_verbs()
    page = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    names = {c.name or c.callback.__name__ for c in app.registered_commands} | {g.name for g in app.registered_groups}
    names -= {"cases", "new"}  # file conveniences (list the shipped case files, write a template case), no computation
    missing = [verb for verb in sorted(names) if f"`designcalc {verb}" not in page]
    assert not missing, f"verbs docs/api.md does not cover from Python: {missing}"
    absent = [verb for verb, call in VERBS.items() if call not in page]
    assert not absent, f"docs/api.md shows no running example of: {absent}"
