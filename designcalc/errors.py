"""Errors raised for bad input.

Every error about user input names the field, the value it got and what is allowed, so that the
command line can print one line and exit with code 2 (see :mod:`designcalc.cli`).
"""

from __future__ import annotations


class DesignCalcError(Exception):
    """Base class of the errors designcalc raises on purpose."""


class InputError(DesignCalcError, ValueError):
    """A value in a case file, a measured file or an argument is not acceptable.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"damper.elastic[3][0]"``.
    value : object
        The value that was given (shown with ``repr``).
    allowed : str
        What would be accepted, in words.
    source : str, optional
        The file the value came from.
    """

    def __init__(self, field: str, value: object, allowed: str, source: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.source = source
        super().__init__(self._message())

    def _message(self) -> str:
        where = f"{self.source}: " if self.source else ""
        shown = repr(self.value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        return f"{where}field '{self.field}' = {shown}: {self.allowed}"

    def with_source(self, source: str) -> "InputError":
        """Return a copy that names the file the value came from."""
        return InputError(self.field, self.value, self.allowed, source)


class SimulationError(DesignCalcError, RuntimeError):
    """The numerical solution could not be completed (e.g. too many events)."""


class OutOfProportionError(SimulationError):
    """A segment's natural period is below the resolution of the record: the inertia and a
    stiffness are out of proportion (the application layer names the case's field,
    :func:`designcalc.app.analyses.out_of_proportion`)."""
