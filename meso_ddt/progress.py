"""The one progress bar of runs and sweeps, on stderr.

On a terminal, and in a Jupyter notebook (its output streams redraw a line
that starts with a carriage return), the bar is redrawn in place (at most
every ``every`` seconds); into a log file it writes one line per tenth of
the work, so a log holds ten lines whatever the run's length. The API's
``progress=False`` (the command line's ``-q``) turns it off.
"""
from __future__ import annotations

import sys
import time


def redraws(stream) -> bool:
    """True where a line can be redrawn in place: a terminal, or a Jupyter
    kernel's output stream (ipykernel's OutStream)."""
    if getattr(stream, "isatty", lambda: False)():
        return True
    return type(stream).__module__.split(".")[0] == "ipykernel"


class Progress:
    """``update(fraction, text)`` draws ``label [#####.....] 42.0% text``."""

    def __init__(self, label: str = "", enabled: bool = True, stream=None, every: float = 0.2,
                 width: int = 30):
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.every = every
        self.width = width
        self.tty = enabled and redraws(self.stream)
        self.last = -1e9
        self.tenth = -1
        self.t0 = time.perf_counter()
        self.drawn = False

    def update(self, fraction: float, text: str = "", force: bool = False) -> None:
        if not self.enabled:
            return
        frac = min(max(float(fraction), 0.0), 1.0)
        now = time.monotonic()
        if self.tty:
            if not force and now - self.last < self.every:
                return
        else:
            tenth = int(10 * frac)
            if tenth == self.tenth:
                return
            self.tenth = tenth
        self.last = now
        fill = int(frac * self.width)
        head = f"{self.label} " if self.label else ""
        line = f"{head}[{'#' * fill}{'.' * (self.width - fill)}] {100 * frac:5.1f}%  {text}"
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        self.stream.flush()
        self.drawn = True

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def close(self) -> None:
        if self.enabled and self.tty and self.drawn:
            self.stream.write("\n")
            self.stream.flush()
