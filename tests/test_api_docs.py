"""The examples of docs/api.md run and print what the page says (doctest, from the repository root)."""

import doctest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_api_page_examples(monkeypatch):
    monkeypatch.chdir(ROOT)
    failures, tried = doctest.testfile(str(ROOT / "docs" / "api.md"), module_relative=False,
                                       optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried > 15 and failures == 0
