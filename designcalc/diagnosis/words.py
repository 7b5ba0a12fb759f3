"""Numbers in words an engineer forwards: evidence, quantities with relative uncertainty, shares.

The diagnosis reports its findings as sentences (``diagnosis.json``: ``discrepancies``,
``remaining_discrepancies``, ``unexplained``); these helpers keep their numbers readable: no
raw 13-digit scores, no "2 ± 4.7e-07 -", a unit on every dimensional number.
"""

from __future__ import annotations

import math

#: the evidence scale of a difference in the information criterion ΔBIC ≈ 2 ln(Bayes factor)
#: (Kass & Raftery 1995, Section 3.2: 0–2 "not worth more than a bare mention", 2–6 "positive",
#: 6–10 "strong", > 10 "very strong"; a Bayes factor above 100, ΔBIC > 9.2, is "decisive" on
#: Jeffreys' scale)
EVIDENCE = ((10.0, "decisive"), (6.0, "strong"), (2.0, "positive"), (-math.inf, "weak"))


def evidence(delta_bic: float) -> str:
    """The evidence of a score difference ΔBIC [-] in words (see :data:`EVIDENCE`)."""
    if not math.isfinite(delta_bic):
        return "decisive" if delta_bic > 0 else "weak"
    return next(word for bound, word in EVIDENCE if delta_bic > bound)


def number(value: float, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits, without a trailing exponent for ordinary sizes."""
    if value is None or not math.isfinite(value):
        return "n/a"
    if value == 0:
        return "0"
    if 1e-3 <= abs(value) < 1e5:
        decimals = max(digits - 1 - int(math.floor(math.log10(abs(value)))), 0)
        return f"{value:.{decimals}f}"
    return f"{value:.{digits - 1}e}"


def unit_text(unit: str) -> str:
    """A unit for prose: dimensionless (``-``) is written as nothing."""
    return "" if unit in ("-", "", None) else f" {unit}"


def quantity(value: float, stderr: float | None, unit: str) -> str:
    """``"10.02 N·m ± 0.55 %"``: the value with its unit and its relative standard error."""
    text = f"{number(value)}{unit_text(unit)}"
    if stderr is None or not math.isfinite(stderr):
        return text + " (uncertainty unknown)"
    if value != 0:
        rel = abs(stderr / value) * 100
        return text + f" ± {rel:.2g} %"
    return text + f" ± {number(stderr, 2)}{unit_text(unit)}"


def percent(share: float) -> str:
    """A share [-] as a percentage with the digits it needs (0.1234 → "12.3 %", 2e-5 → "0.002 %")."""
    if share is None or not math.isfinite(share):
        return "n/a"
    return f"{share * 100:.3g} %"


def score(delta_bic: float) -> str:
    """A score difference for prose: "2.6e+12" rather than "2564153264847"."""
    return f"{delta_bic:.0f}" if abs(delta_bic) < 1e5 else f"{delta_bic:.2g}"
