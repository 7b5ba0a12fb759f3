"""Where the templates are: the repository's top-level ``templates/`` directory, next to
``designcalc/`` and ``cases/`` (``templates/cases/KIND.toml``, the case templates of ``designcalc
new``; ``templates/report/``, the report templates and style sheet).

The wheel carries the same files as the package data of ``designcalc.templates``
(``pyproject.toml`` maps that package to the top-level directory), so an installed wheel has them in
``site-packages/designcalc/templates/``. :func:`template_dir` looks there first and then in the
source tree (a checkout on ``PYTHONPATH`` or an editable install, where ``designcalc/templates``
does not exist): one lookup for every kind of install.
"""

from __future__ import annotations

from pathlib import Path

#: the package directory (``designcalc/``)
_PACKAGE = Path(__file__).resolve().parents[1]
#: the template directories: installed wheel first, then the source tree
ROOTS = (_PACKAGE / "templates", _PACKAGE.parent / "templates")
#: what each directory of templates holds
KINDS = {"cases": "the case templates of 'designcalc new'", "report": "the report templates"}


def template_dir(kind: str) -> Path:
    """The directory of one kind of templates (``"cases"`` or ``"report"``).

    Raises
    ------
    FileNotFoundError
        When neither an installed wheel nor the source tree has it (a broken install).
    """
    if kind not in KINDS:
        raise ValueError(f"template kind {kind!r} is not one of {', '.join(KINDS)}")
    for root in ROOTS:
        if (root / kind).is_dir():
            return root / kind
    raise FileNotFoundError(f"{KINDS[kind]} are not installed: no {kind}/ in "
                            + " or ".join(str(r) for r in ROOTS))
