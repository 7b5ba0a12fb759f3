"""The vocabulary of a report: sections made of blocks.

A report is a title block, an inputs table, a list of :class:`Section` objects and a reference
list. A section is a title plus a list of blocks; every block kind has one macro in
``templates/blocks.html.j2`` that only formats it (no arithmetic in templates). All numbers are
stored in SI and formatted by the template filters with a display unit (see
:mod:`designcalc.report.render`).

Capabilities that contribute a section (sizing, modal, run-up, diagnosis, ...) build it from these
blocks; the interface is documented in ``docs/report.md``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

#: equation status tags (``equations.md``): shown next to each equation's citation
STATUSES = {
    "SEED": "",  # readable in the paper: no mark
    "FIX": "[FIX]",  # the printed form is wrong or garbled; the corrected form is shown (a footnote)
    "DERIVED": "[DERIVED]",  # derived from first principles for designcalc
    "RECON": "[RECON]",  # a reconstruction, NOT the authors' form
}

#: the word printed next to an equation's citation for its status
STATUS_WORDS = {"SEED": "", "FIX": "corrected", "DERIVED": "derived", "RECON": "reconstructed"}
#: the start of an equation's footnote for its status
STATUS_FOOTNOTES = {"SEED": "", "FIX": "Corrected from the paper", "DERIVED": "Derived for designcalc",
                    "RECON": "Reconstructed, not the authors' form"}


@dataclass(frozen=True)
class Paragraph:
    """Plain text (escaped); ``emphasis`` renders it as a note box."""

    text: str
    emphasis: bool = False
    kind: str = field(default="paragraph", init=False)


@dataclass(frozen=True)
class Column:
    """A table column: heading, quantity kind (``"angle"``, ``"torque"``, ... or None for text and
    plain numbers) or explicit display unit, and significant digits.

    ``kind`` is a key of :data:`designcalc.report.render.DISPLAY_UNITS`; ``unit`` (a pint unit
    such as ``"N*m/deg"``) overrides the kind's display unit; ``count``: the column counts
    something (a whole number prints as one: ``8``, not ``8.000``).
    """

    heading: str
    kind: str | None = None
    unit: str | None = None
    digits: int = 4
    count: bool = False


@dataclass(frozen=True)
class Value:
    """A table cell carrying its own unit (for tables whose rows have different units): an SI
    value, its quantity kind (or an explicit display ``unit``) and significant digits."""

    si: Any
    kind: str | None = None
    digits: int = 4
    unit: str | None = None
    count: bool = False


@dataclass(frozen=True)
class Table:
    """Rows of cells under :class:`Column` headings; numeric cells are SI floats (None = "—") or
    :class:`Value` objects that carry their own unit."""

    columns: Sequence[Column]
    rows: Sequence[Sequence[Any]]
    caption: str = ""
    kind: str = field(default="table", init=False)

    def __post_init__(self):
        for n, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(f"table row {n} has {len(row)} cells for {len(self.columns)} columns")


@dataclass(frozen=True)
class Figure:
    """An inline figure: a ``data:`` URI (SVG or PNG) and its caption.

    Build it with :func:`designcalc.report.figures.figure_block` from a matplotlib figure.
    """

    data_uri: str
    caption: str
    alt: str = ""
    kind: str = field(default="figure", init=False)

    def __post_init__(self):
        if not self.data_uri.startswith("data:image/"):
            raise ValueError("a report figure must be an inline data: URI (the report is offline)")


@dataclass(frozen=True)
class Equation:
    """A displayed equation: rendered SVG (data URI), its LaTeX (alt text), what it is, where it
    comes from ("Krak 2016, Eq. 15") and its status tag (see :data:`STATUSES`)."""

    data_uri: str
    latex: str
    description: str
    citation: str
    status: str = "SEED"
    note: str = ""
    kind: str = field(default="equation", init=False)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"equation status must be one of {sorted(STATUSES)}")

    @property
    def mark(self) -> str:
        """``"[FIX]"``, ``"[RECON]"``, ``"[DERIVED]"`` or ``""`` (the provenance tag of docs/equations.md;
        a report prints :attr:`word` and :attr:`footnote` instead)."""
        return STATUSES[self.status]

    @property
    def word(self) -> str:
        """What the status tag means, as printed next to the citation (``"corrected"``, ...)."""
        return STATUS_WORDS[self.status]

    @property
    def footnote(self) -> str:
        """The note as a sentence a person reads: what the status means and the note in plain
        notation (no bracketed tags, no ASCII carets: :func:`designcalc.report.render.math_text`)."""
        from .render import math_text

        note = math_text(re.sub(r"\[[A-Z +]+\]", "", self.note)).strip()
        lead = STATUS_FOOTNOTES[self.status]
        if note and lead:
            return f"{lead}: {note[0].lower() + note[1:] if note[:2].isalpha() and note[1].islower() else note}"
        return note or lead


@dataclass(frozen=True)
class Check:
    """One requirement of a design card: what, the value reached, the limit, and pass/fail."""

    requirement: str
    value: str
    limit: str
    passed: bool


@dataclass(frozen=True)
class Checklist:
    """Requirements with pass/fail marks (e.g. the rig design card of the sizing capability)."""

    checks: Sequence[Check]
    caption: str = ""
    kind: str = field(default="checklist", init=False)


Block = Paragraph | Table | Figure | Equation | Checklist


@dataclass(frozen=True)
class Section:
    """A report section.

    Parameters
    ----------
    key : str
        Identifier (HTML anchor), e.g. ``"sizing"``.
    title : str
        Heading.
    blocks : sequence of Block
        Content, in order.
    references : sequence of str
        Keys of :data:`designcalc.report.references.BIBLIOGRAPHY` (or full citation strings) the
        section relies on; they are collected into the report's reference list.
    summary : sequence of Block
        The few figures and checks a designer looks for first (a :class:`Table` of results and a
        :class:`Checklist`); the report shows them on its first page under the section's title.
    """

    key: str
    title: str
    blocks: Sequence[Block]
    references: Sequence[str] = ()
    summary: Sequence[Block] = ()

    @classmethod
    def coerce(cls, key: str, data: Any) -> "Section":
        """Accept a :class:`Section` or a mapping ``{"title", "blocks", "references"}``."""
        if isinstance(data, Section):
            return data
        if isinstance(data, Mapping) and "title" in data and "blocks" in data:
            return cls(key=str(data.get("key", key)), title=str(data["title"]),
                       blocks=tuple(data["blocks"]), references=tuple(data.get("references", ())))
        raise TypeError(f"report section provider '{key}' returned {type(data).__name__}; expected a "
                        "designcalc.report.Section (or a mapping with 'title' and 'blocks'), see docs/report.md")
