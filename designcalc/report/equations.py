"""Equations of the reports: sympy expression -> LaTeX (``sympy.latex``) -> SVG (ziamath).

No network and no JavaScript: ziamath typesets the LaTeX with its bundled STIX Two Math font into
an SVG, embedded as a base64 ``data:image/svg+xml`` URI. The LaTeX string is kept as the image's
alt text.
"""

from __future__ import annotations

import base64
from functools import lru_cache

import sympy as sp

from .blocks import Equation


@lru_cache(maxsize=256)
def latex_svg_uri(latex: str, size: float = 15.0) -> str:
    """Typeset a LaTeX math string with ziamath and return an SVG data URI."""
    import ziamath

    svg = ziamath.Math.fromlatex(latex, size=size).svg()
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")


def to_latex(expr) -> str:
    """LaTeX of a sympy expression, keeping the written order of terms; strings pass through."""
    if isinstance(expr, str):
        return expr
    return sp.latex(expr, order="none")


def equation(expr, description: str, citation: str, status: str = "SEED", note: str = "") -> Equation:
    """An :class:`~designcalc.report.blocks.Equation` block.

    Parameters
    ----------
    expr : sympy expression or str
        The equation (a ``sympy.Eq`` or any expression); a string is taken as LaTeX.
    description : str
        What it is, in words.
    citation : str
        Where it comes from, e.g. ``"Krak 2016, Eq. 15"``.
    status : {'SEED', 'FIX', 'DERIVED', 'RECON'}
        Tag of ``equations.md``: FIX and RECON are marked in the report.
    note : str
        What was corrected or reconstructed.
    """
    from .render import math_text

    latex = to_latex(expr)
    return Equation(data_uri=latex_svg_uri(latex), latex=latex, description=math_text(description),
                    citation=math_text(citation), status=status, note=note)


def status_of(tag: str | None) -> tuple[str, str]:
    """Map an equation's tag text to (status, note about the tag): ``"[RECON]"`` -> RECON, ...

    Tags that are not one of SEED/FIX/DERIVED/RECON (e.g. "this project") map to DERIVED and the
    original text is kept in the note."""
    text = (tag or "").strip()
    upper = text.upper()
    for status in ("RECON", "FIX"):
        if status in upper:
            return status, "" if upper.strip("[]") == status else text
    if "DERIVED" in upper:
        return "DERIVED", "" if upper.strip("[]") == "DERIVED" else text
    if upper.strip("[]") in ("SEED", ""):
        return "SEED", ""
    return "DERIVED", text


def equation_blocks(entries, status_key: str = "tag") -> list:
    """Equation blocks from the equation entries the numerical core returns for reports: dicts
    with ``latex``, ``name``/``key``, ``citation``, a tag under ``status_key`` (or ``status``,
    ``mark``) and an optional ``note``."""
    blocks = []
    for e in entries or ():
        status, tag_note = status_of(e.get(status_key) or e.get("status") or e.get("mark"))
        note = " ".join(x for x in (e.get("note") or "", tag_note) if x)
        blocks.append(equation(e["latex"], e.get("name") or e.get("key") or "", e.get("citation", ""),
                               status, note))
    return blocks
