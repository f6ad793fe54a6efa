"""Progress of long phases (runs, studies, figures, report, videos), on a terminal or in a log.

On a terminal a :mod:`tqdm` bar redraws in place. Off a terminal (a log file, CI, a pipe) a
redrawn bar is useless: :func:`progress` then prints one complete line (done/total, elapsed,
ETA, in tqdm's own format) at most every :data:`LOG_INTERVAL` seconds and a final line when
the phase ends, so a log shows that a long phase is alive. ``quiet`` shows nothing.

Every bar writes to stderr; messages that must not break a bar go through :func:`note`.

Example:
    >>> with progress(10, "runs", unit="run", quiet=True) as bar:
    ...     for _ in range(10):
    ...         bar.update()
"""

from __future__ import annotations

import sys
import time
from typing import IO, Any

from tqdm import tqdm

#: seconds between two progress lines off a terminal
LOG_INTERVAL = 5.0
#: one log line: phase, done/total, share, elapsed, ETA, rate
LOG_FORMAT = ("{desc}: {n_fmt}/{total_fmt} ({percentage:.0f} %), {elapsed} elapsed, "
              "ETA {remaining}, {rate_fmt}")
#: the same for a phase of unknown length
LOG_FORMAT_OPEN = "{desc}: {n_fmt} {unit}s, {elapsed} elapsed, {rate_fmt}"


class LogBar(tqdm):  # type: ignore[type-arg]
    """A tqdm bar for a stream that is not a terminal: whole lines, one every
    ``mininterval`` seconds and one at the end, instead of carriage-return redraws."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("mininterval", LOG_INTERVAL)
        kwargs["miniters"] = 1
        kwargs["dynamic_ncols"] = False
        kwargs["ncols"] = None
        kwargs.setdefault("bar_format", LOG_FORMAT if kwargs.get("total") else LOG_FORMAT_OPEN)
        self._last_line = -float("inf")
        self._last_n = -1
        super().__init__(*args, **kwargs)

    def display(self, msg: str | None = None, pos: int | None = None) -> bool:
        """Print the state as one line, at most every ``mininterval`` seconds."""
        now = time.monotonic()
        done = self.total is not None and self.n >= self.total
        if not done and now - self._last_line < self.mininterval:
            return True
        if (self.n == 0 and not done) or self.n == self._last_n:
            return True  # nothing new since the last line
        self._last_line, self._last_n = now, self.n
        fp = self.fp
        fp.write((msg or self.__str__()).strip() + "\n")
        fp.flush()
        return True

    def close(self) -> None:
        """Print the final line (if anything was done since the last one), then close."""
        disabled: bool = bool(getattr(self, "disable", True))
        if not disabled and self.n:
            self._last_line = -float("inf")
            self.display()
        self.disable: bool = True  # tqdm's own close would redraw with a carriage return
        super().close()


def is_terminal(stream: IO[str] | None = None) -> bool:
    """True when ``stream`` (default stderr) is an interactive terminal."""
    s = stream if stream is not None else sys.stderr
    try:
        return bool(s.isatty())
    except (AttributeError, ValueError):
        return False


def progress(total: int | None, desc: str, *, unit: str = "it", quiet: bool = False,
             leave: bool = True, file: IO[str] | None = None) -> tqdm:  # type: ignore[type-arg]
    """A progress bar for ``total`` steps of the phase ``desc``.

    Args:
        total: the number of steps (None: unknown, then the lines show the count and rate).
        desc: the phase, as the bar's label (e.g. ``"runs"``, ``"figures"``).
        unit: what one step is (``"run"``, ``"figure"``, ``"frame"``).
        quiet: show nothing.
        leave: keep the terminal bar after the phase ends.
        file: the stream (default stderr).

    Returns:
        A tqdm bar (use ``update``, ``set_postfix_str``, ``close`` or ``with``).
    """
    fp = file if file is not None else sys.stderr
    if quiet:
        return tqdm(total=total, desc=desc, unit=unit, disable=True, file=fp)
    if is_terminal(fp):
        return tqdm(total=total, desc=desc, unit=unit, leave=leave, file=fp)
    return LogBar(total=total, desc=desc, unit=unit, file=fp)


def note(message: str, file: IO[str] | None = None) -> None:
    """Write one line without breaking an active terminal bar (stderr by default)."""
    tqdm.write(message, file=file if file is not None else sys.stderr)
