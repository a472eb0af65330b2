"""Progress of long work, on stderr: a tqdm bar on a terminal, a plain line
now and then on anything else (a pipe or a log file gets no carriage
returns).  Nothing here writes to stdout, so ``--json`` output stays one
object.
"""
from __future__ import annotations

import os
import sys
import threading
import time

__all__ = ["Progress"]


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError, OSError):
        return False


def _width(stream) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, ValueError, OSError):
        return 0


class Progress:
    """Progress of ``desc``: ``update(n)`` counts done items out of ``total``
    (None: unknown; ``unit=None``: nothing is counted, only stages),
    ``stage(name)`` names the step under way, ``note(text)``
    shows a short status (the parameter a continuation reached).

    On a terminal (``terminal=None`` asks ``stream``) a tqdm bar whose clock
    keeps running between updates, so that a first step that compiles for a
    minute still shows it is working; elsewhere plain lines: one per stage,
    one every ``line_every`` seconds, and one when done.  Nothing shows for
    work that ends within ``delay`` seconds.  Without tqdm installed the
    lines are used on a terminal too.  Use it as a context manager, or call
    :meth:`close`.

    Parameters
    ----------
    desc : str
        What is under way.
    total : float, optional
        The items to do (None: unknown).
    unit : str or None, optional
        The items' unit (None: no count, stages only).
    initial : float, optional
        The items already done.
    stream : file, optional
        Where it writes (default: stderr).
    terminal : bool, optional
        Draw a bar (default: whether ``stream`` is a terminal).
    delay : float, optional
        Seconds before anything shows.
    line_every : float, optional
        Seconds between plain lines off a terminal.
    tick : float, optional
        Seconds between the bar's clock updates.
    """

    def __init__(self, desc: str, total: float | None = None, *, unit: str | None = "it", initial: float = 0,
                 stream=None, terminal: bool | None = None, delay: float = 0.0, line_every: float = 10.0,
                 tick: float = 1.0):
        self.desc, self.total, self.unit, self.n = desc, total, unit, initial
        self.stream = stream if stream is not None else sys.stderr
        self.delay, self.line_every = delay, line_every
        self._start = time.perf_counter()
        self._last_line = None          # when the last plain line was written (None: none yet)
        self._note = self._stage = ""
        self._bar = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        if terminal is None:
            terminal = _is_terminal(self.stream)
        if terminal:
            try:
                from tqdm import tqdm  # the optional 'sweep' extra: without it, plain lines
            except ImportError:
                tqdm = None
            if tqdm is not None:
                # a terminal that reports no width (a bare pseudo-terminal) gets 80 columns, not an empty bar
                width = {"dynamic_ncols": True} if _width(self.stream) else {"ncols": 80, "nrows": 20}
                if unit is None:   # stages only, nothing counted: the stage and the clock
                    width["bar_format"] = "{desc} [{elapsed}]"
                self._bar = tqdm(total=total, initial=initial, desc=desc, unit=unit or "it", file=self.stream,
                                 smoothing=0.1, delay=delay, **width)
        if self._bar is None and delay <= 0:
            self._line(self._status())
        self._ticker = threading.Thread(target=self._tick, args=(tick,), daemon=True)
        self._ticker.start()

    # -- rendering -------------------------------------------------------------
    def _elapsed(self) -> float:
        return time.perf_counter() - self._start

    def _tick(self, every: float) -> None:
        while not self._stop.wait(every):
            with self._lock:
                if self._bar is not None:
                    if self._elapsed() >= self.delay:
                        self._bar.refresh()
                elif self._last_line is None:
                    if self._elapsed() >= self.delay:
                        self._line(self._status())
                elif time.perf_counter() - self._last_line >= self.line_every:
                    self._line(self._status())

    def _line(self, text: str) -> None:
        try:
            print(f"{self.desc}: {text}", file=self.stream, flush=True)
        except (OSError, ValueError):   # stderr gone: progress is not worth failing for
            pass
        self._last_line = time.perf_counter()

    def _status(self, what: str = "") -> str:
        parts = [what or self._stage or "working"]
        if self.total or self.n:
            count = f"{self.n:g}" + (f" of {self.total:g}" if self.total else "") + f" {self.unit}"
            if self.total:
                count += f" ({100 * self.n / self.total:.0f} %)"
            parts.append(count)
        if self._note:
            parts.append(self._note)
        parts.append(f"{self._elapsed():.0f} s")
        return ", ".join(parts)

    # -- what the work says ------------------------------------------------------
    def update(self, n: float = 1) -> None:
        with self._lock:
            self.n += n
            if self._bar is not None:
                self._bar.update(n)

    def note(self, text: str) -> None:
        with self._lock:
            self._note = text
            if self._bar is not None:
                self._bar.set_postfix_str(text, refresh=False)

    def stage(self, name: str) -> None:
        with self._lock:
            self._stage = name
            if self._bar is not None:
                self._bar.set_description_str(f"{self.desc}: {name}")
            elif self._last_line is not None or self._elapsed() >= self.delay:
                self._line(self._status())

    def close(self, stopped: bool = False) -> None:
        """End the display; ``stopped``: the work ended early (an error)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._ticker.join()
        with self._lock:
            if self._bar is not None:
                self._bar.set_description_str(self.desc, refresh=False)
                self._bar.close()
                self._bar = None
            elif self._last_line is not None:   # say how it ended where it was said that it started
                self._stage = ""
                self._line(self._status("stopped" if stopped else "done"))

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        self.close(stopped=kind is not None)
        return False
