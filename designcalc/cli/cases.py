"""``designcalc cases``: the shipped cases (``cases/*.toml`` of the repository), one per line.

The shipped cases live in the repository's ``cases/`` directory next to the package (as
``tests/conftest.py`` finds them); a wheel install has no such directory: the verb says so in one
line and exits 2. Only files with a ``[case]`` table are cases: the target files of ``designcalc
fit`` and the measured-metrics files of ``diagnose --measured-metrics`` beside them are skipped.
"""

from __future__ import annotations

from pathlib import Path

import typer

from . import app, fail


def cases_dir() -> Path:
    """The repository's ``cases/`` directory (next to the ``designcalc`` package)."""
    return Path(__file__).resolve().parents[2] / "cases"


def shipped_cases(directory: Path) -> list[tuple[str, str, str, Path]]:
    """(id, model, title, path) of every case file in ``directory``, sorted by id. Files that are
    not TOML or have no ``[case]`` table are skipped."""
    import tomllib

    found = []
    for path in sorted(directory.glob("*.toml")):
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8-sig"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            continue
        info = doc.get("case")
        if not isinstance(info, dict):
            continue
        found.append((str(info.get("id", path.stem)), str(info.get("model", "?")), str(info.get("title", "")), path))
    return sorted(found, key=lambda c: (c[0], c[3].name))


@app.command("cases")
def cases() -> None:
    """List the shipped cases (cases/*.toml of the repository): id, model kind and title, one per line.

    Example: designcalc cases"""
    directory = cases_dir()
    found = shipped_cases(directory) if directory.is_dir() else []
    if not found:
        fail(f"no shipped cases: designcalc is installed without the repository's cases/ directory "
             f"(looked in {directory}); run it from a source checkout, or write a case with 'designcalc new KIND --out FILE'")
    w_id = max(len(c[0]) for c in found)
    w_model = max(len(c[1]) for c in found)
    for case_id, model, title, _ in found:
        typer.echo(f"{case_id:<{w_id}}  {model:<{w_model}}  {title}".rstrip())
