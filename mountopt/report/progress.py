"""Progress of long runs: a bar (tqdm) when stderr is a terminal, plain lines otherwise.

Multi-start (``solve``), identification, coupling sweeps and ``reproduce`` report through one
:class:`Progress`. On a terminal the bar counts the steps and each step's line is written above
it; in a pipe, a log or CI, the same lines are printed alone, one per step (never a carriage
return), so logs stay readable. Documented in ``docs/figures.md`` (Progress).
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress", "is_terminal"]


def is_terminal(stream) -> bool:
    """True when ``stream`` is an interactive terminal."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # a closed or a fake stream
        return False


class Progress:
    """``progress(done, total, text=None)``: one step done out of ``total``.

    Parameters
    ----------
    what : str
        Name of the run (the bar's title).
    stream : file, optional
        Default ``sys.stderr``.
    delay_s : float [s]
        Show nothing until the run has lasted this long (a fast sweep stays silent); the last
        step is then shown only if earlier ones were.
    bar : bool, optional
        Force the bar on or off (default: on when ``stream`` is a terminal and tqdm imports).
    unit : str
        What a step counts (``"frequencies"``), in the plain line ``what: done/total unit``.
    """

    def __init__(self, what: str, stream=None, delay_s: float = 0.0, bar: bool | None = None,
                 unit: str = ""):
        self.what = what
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.delay_s = float(delay_s)
        self.start = time.perf_counter()
        self.shown = False
        self._bar = None
        self._want_bar = is_terminal(self.stream) if bar is None else bar

    def _make_bar(self, total: int):
        try:
            from tqdm import tqdm
        except ImportError:  # tqdm is a dependency; a broken install falls back to lines
            self._want_bar = False
            return None
        return tqdm(total=total, desc=self.what, file=self.stream, leave=True,
                    dynamic_ncols=True, unit=f" {self.unit}" if self.unit else "it")

    def __call__(self, done: int, total: int, text: str | None = None) -> None:
        if done < total and time.perf_counter() - self.start < self.delay_s:
            return
        if self.delay_s > 0.0 and not self.shown and done >= total:
            return
        self.shown = True
        if self._want_bar and self._bar is None:
            self._bar = self._make_bar(total)
        if self._bar is not None:
            if self._bar.total != total:
                self._bar.total = total
            self._bar.update(done - self._bar.n)
            if text:
                self._bar.write(text, file=self.stream)
            if done >= total:
                self.close()
            return
        line = text if text else f"{self.what}: {done}/{total}" + (f" {self.unit}" if self.unit
                                                                     else "")
        self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Finish the bar (a no-op for plain lines)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
