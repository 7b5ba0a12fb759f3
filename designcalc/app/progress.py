"""Progress of a long job on stderr: the one progress display of every verb.

On a terminal a tqdm bar. Off a terminal (CI, a pipe, stderr redirected to a file) plain lines,
no control characters and no carriage returns::

    designcalc: diagnose: 3/12 fits (25 %), 41 s

the first after :data:`FIRST_SECONDS`, then at most one every :data:`EVERY_SECONDS` (the environment
variable ``DESIGNCALC_PROGRESS_SECONDS`` sets the interval; the first line comes after 40 % of it,
and ``0`` writes a line at every update). A job shorter than the first delay writes nothing. A
heartbeat thread writes the line also while one step takes long (a compilation, one slow fit),
with the time running and the count where it was.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time

#: seconds between two plain lines off a terminal (``DESIGNCALC_PROGRESS_SECONDS`` overrides it)
EVERY_SECONDS = 5.0
#: seconds before the first plain line (40 % of the interval)
FIRST_SECONDS = 0.4 * EVERY_SECONDS
ENVIRONMENT = "DESIGNCALC_PROGRESS_SECONDS"


def interval() -> float:
    """The seconds between two plain lines [s]: ``DESIGNCALC_PROGRESS_SECONDS`` or :data:`EVERY_SECONDS`
    (a value that is not a number >= 0 is ignored)."""
    text = os.environ.get(ENVIRONMENT)
    try:
        value = float(text) if text is not None else EVERY_SECONDS
    except ValueError:
        return EVERY_SECONDS
    return value if math.isfinite(value) and value >= 0 else EVERY_SECONDS


def plural(unit: str, n: int) -> str:
    """``unit`` for a count: ``1 fit``, ``3 fits``."""
    return unit if n == 1 else unit + "s"


class Progress:
    """Progress of one job (see the module docstring). Call it as ``progress(done, total, label)``:
    the display appears at the first call, its total follows ``total`` (work whose extent is known
    stage by stage), ``label`` is shown after the bar on a terminal (plain lines leave it out: it
    may hold names for the developer). ``detail`` (a callable returning text, e.g. ``"2 failed"``)
    is added to every plain line. ``close()`` ends the display.

    Parameters
    ----------
    what : str
        The verb or job (``"diagnose"``), printed after ``designcalc:``.
    unit : str
        One unit of work (``"fit"``, ``"point"``), in the singular.
    stream : file, optional
        Where to write (default ``sys.stderr``).
    interactive : bool, optional
        Force the tqdm bar (True) or the plain lines (False); default: the bar on a terminal.
    """

    def __init__(self, what: str, unit: str, stream=None, interactive: bool | None = None, detail=None):
        self.what, self.unit, self.detail = what, unit, detail
        self.stream = sys.stderr if stream is None else stream
        if interactive is None:
            interactive = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interactive = interactive
        self.done, self.total = None, None
        self.written = None  # (done, total) of the last plain line
        self.t0 = time.monotonic()
        self.every = interval()
        self._next = self.t0 + 0.4 * self.every
        self._bar = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None

    # -------------------------------------------------------------- updates
    def __call__(self, done: int, total: int, label: str | None = None) -> None:
        self.done, self.total = int(done), int(total)
        if self.interactive:
            self._bar_update(label)
            return
        if self._thread is None and self.every > 0:
            self._thread = threading.Thread(target=self._heartbeat, name=f"progress {self.what}", daemon=True)
            self._thread.start()
        if time.monotonic() >= self._next:
            self.line()

    def start(self) -> None:
        """Start the clock and the heartbeat before the first count is known (a single long step)."""
        if self.interactive or self._thread is not None or self.every <= 0:
            return
        self._thread = threading.Thread(target=self._heartbeat, name=f"progress {self.what}", daemon=True)
        self._thread.start()

    def text(self) -> str:
        """The plain line (without the newline)."""
        parts = []
        if self.total:
            pct = 100.0 * self.done / self.total
            parts.append(f"{self.done}/{self.total} {plural(self.unit, self.total)} ({pct:.0f} %)")
        elif self.done is not None:
            parts.append(f"{self.done} {plural(self.unit, self.done)}")
        if self.detail is not None:
            parts.append(self.detail())
        parts.append(f"{time.monotonic() - self.t0:.0f} s")
        return f"designcalc: {self.what}: " + ", ".join(p for p in parts if p)

    def line(self) -> None:
        """Write the plain line now."""
        with self._lock:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self.written = (self.done, self.total)
            self._next = time.monotonic() + self.every

    def _heartbeat(self) -> None:
        while not self._stop.wait(max(self._next - time.monotonic(), 0.05)):
            if time.monotonic() >= self._next:
                self.line()

    def _bar_update(self, label: str | None) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=self.what, unit=self.unit, file=self.stream,
                             dynamic_ncols=True, leave=False)
        if self._bar.total != self.total:
            self._bar.total = self.total
        self._bar.update(self.done - self._bar.n)
        if label:
            self._bar.set_postfix_str(label, refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        """End the display: the bar is removed, the heartbeat stopped."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> "Progress":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()
