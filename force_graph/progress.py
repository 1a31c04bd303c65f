"""Progress for long runs: a bar when the total is known, a live status line when it is not.

    from force_graph import progress
    with progress.Bar(total=duration_s, desc="fig9", unit="s", precision=2) as bar:
        for k in range(n):
            ...
            if k % 500 == 0:             # update in chunks
                bar.set(k * dt)
    for case in progress.track(cases, desc="fig9 cases", unit="case"):
        ...
    progress.done([out])                 # "outputs in: out/pfeffer1989/fig9/"

Everything goes to stderr (results on stdout and in files are untouched). On a TTY the
line is redrawn in place by ``tqdm`` (at most every :data:`TTY_INTERVAL_S`); on anything
else (CI logs, pipes, pytest capture) a plain line is printed at most every
:data:`LOG_INTERVAL_S`, plus one final line on close, so logs stay readable.
``FG_PROGRESS=0`` (or ``false``/``no``/``off``) turns bars and status lines off;
:func:`done` always prints. An update costs a counter increment and, every ``every``
updates, one clock read: no formatting happens between two emitted lines.
"""

from __future__ import annotations

import abc
import os
import sys
import time
from pathlib import Path
from typing import Callable, Iterable, Iterator, TextIO, TypeVar

import tqdm as _tqdm

ENV = "FG_PROGRESS"
"""Environment variable: ``0`` / ``false`` / ``no`` / ``off`` turns progress output off."""
TTY_INTERVAL_S = 0.2
"""Shortest time between two redraws on a terminal [s]."""
LOG_INTERVAL_S = 5.0
"""Shortest time between two plain lines when stderr is not a terminal [s]."""

T = TypeVar("T")


class _Tqdm(_tqdm.tqdm):
    monitor_interval = 0  # no tqdm monitor thread: our own throttle decides when to draw


def enabled() -> bool:
    """Whether progress output is on (``FG_PROGRESS`` is unset or not a false word)."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "false", "no", "off")


def _is_tty(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or not a real file
        return False


_active_tty: list["_Line"] = []


class _Line(abc.ABC):
    """Common part of :class:`Bar` and :class:`Status`: throttling, TTY vs plain line, on/off."""

    def __init__(self, desc: str, *, stream: TextIO | None, interval_s: float | None,
                 clock: Callable[[], float], every: int, tty: bool | None) -> None:
        if every < 1:
            raise ValueError(f"every must be >= 1 [updates], got {every!r}")
        self.desc = desc
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled()
        self.tty = _is_tty(self.stream) if tty is None else tty
        self.interval_s = (TTY_INTERVAL_S if self.tty else LOG_INTERVAL_S) if interval_s is None else interval_s
        self.clock = clock
        self.every = int(every)
        self.lines = 0
        """Plain lines written so far [count] (0 in TTY mode)."""
        self._skip = 0
        self._t0 = clock() if self.enabled else 0.0
        self._last = self._t0
        self._dirty = False
        self._closed = not self.enabled
        self._tq: _tqdm.tqdm | None = None

    def _tick(self) -> None:
        """Called by every update: emit if ``every`` updates passed and the interval is up."""
        self._dirty = True
        self._skip += 1
        if self._skip < self.every:
            return
        self._skip = 0
        now = self.clock()
        if now - self._last >= self.interval_s:
            self._last = now
            self._emit(now)

    def _emit(self, now: float) -> None:
        self._dirty = False
        if self.tty:
            self._draw()
        else:
            self.stream.write(self._plain(now) + "\n")
            self.stream.flush()
            self.lines += 1

    @abc.abstractmethod
    def _draw(self) -> None:
        """Redraw the line in place (TTY)."""

    @abc.abstractmethod
    def _plain(self, now: float) -> str:
        """The plain line printed off a TTY."""

    def close(self) -> None:
        """Final line (plain mode) or final redraw left on screen (TTY mode); idempotent."""
        if self._closed:
            return
        self._closed = True
        if self.tty:
            self._draw()
            if self._tq is not None:
                self._tq.close()
            if self in _active_tty:
                _active_tty.remove(self)
        else:
            self._emit(self.clock())

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Bar(_Line):
    """Progress over a known ``total`` (plant seconds, messages, cases)."""

    def __init__(self, total: float, desc: str = "", unit: str = "it", *, precision: int = 0,
                 stream: TextIO | None = None, interval_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic, every: int = 1, tty: bool | None = None) -> None:
        """Args:
        total: Value at the end, in ``unit`` (> 0; a total of 0 shows 100 %).
        desc: What runs (first word of the line).
        unit: Unit of ``total`` (``s`` for plant seconds, ``msg``, ``case``).
        precision: Decimals shown for the value and total.
        stream: Where to write (default ``sys.stderr``).
        interval_s: Shortest time between two lines [s] (default by TTY or not).
        clock: Monotonic clock [s] (tests pass a fake one).
        every: Read the clock only every this many updates.
        tty: Force terminal (True) or plain-line (False) mode; None = ``stream.isatty()``.
        """
        super().__init__(desc, stream=stream, interval_s=interval_s, clock=clock, every=every, tty=tty)
        if not (total >= 0):
            raise ValueError(f"total must be >= 0, got {total!r}")
        self.total = total
        self.unit = unit
        self.precision = int(precision)
        self.n: float = 0
        self._note: str | Callable[[], str] = ""
        if self.enabled and self.tty:
            p = self.precision
            fmt = (f"{{desc}}: {{percentage:3.0f}}%|{{bar}}| {{n:.{p}f}}/{{total:.{p}f}} {unit} "
                   f"[{{elapsed}}<{{remaining}}{{postfix}}]")
            self._tq = _Tqdm(total=total, desc=desc, unit=unit, file=self.stream, bar_format=fmt,
                             mininterval=0, maxinterval=0, smoothing=0, dynamic_ncols=True, leave=True)
            _active_tty.append(self)

    def update(self, n: float = 1, note: str | Callable[[], str] | None = None) -> None:
        """Add ``n`` to the value; ``note``: text shown after the bar (a callable is called only
        when a line is drawn)."""
        if self._closed:
            return
        self.n += n
        if note is not None:
            self._note = note
        self._tick()

    def set(self, value: float, note: str | Callable[[], str] | None = None) -> None:
        """Set the value (e.g. plant time reached [s]); ``note`` as in :meth:`update`."""
        if self._closed:
            return
        self.n = value
        if note is not None:
            self._note = note
        self._tick()

    def _note_text(self) -> str:
        return self._note() if callable(self._note) else self._note

    def _draw(self) -> None:
        if self._tq is not None:
            self._tq.n = min(self.n, self.total)
            self._tq.set_postfix_str(self._note_text(), refresh=False)
            self._tq.refresh()

    def _plain(self, now: float) -> str:
        pct = 100.0 * min(self.n / self.total, 1.0) if self.total else 100.0
        p = self.precision
        note = self._note_text()
        return (f"{self.desc}: {pct:3.0f}% {self.n:.{p}f}/{self.total:.{p}f} {self.unit} "
                f"({now - self._t0:.0f} s{', ' + note if note else ''})")


class Status(_Line):
    """A live status line for runs of unknown length (a recording: messages, MB, lost)."""

    def __init__(self, desc: str = "", *, stream: TextIO | None = None, interval_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic, every: int = 1, tty: bool | None = None) -> None:
        """Args as :class:`Bar` (no total)."""
        super().__init__(desc, stream=stream, interval_s=interval_s, clock=clock, every=every, tty=tty)
        self._text: str | Callable[[], str] = ""
        if self.enabled and self.tty:
            self._tq = _Tqdm(total=None, desc=desc, file=self.stream, bar_format="{desc}", mininterval=0,
                             maxinterval=0, dynamic_ncols=True, leave=True)
            _active_tty.append(self)

    def update(self, text: str | Callable[[], str]) -> None:
        """New status; pass a callable to have the text built only when a line is due."""
        if self._closed:
            return
        self._text = text
        self._tick()

    def _render(self) -> str:
        text = self._text() if callable(self._text) else self._text
        return f"{self.desc}: {text}" if self.desc else text

    def _draw(self) -> None:
        if self._tq is not None:
            self._tq.set_description_str(self._render(), refresh=True)

    def _plain(self, now: float) -> str:
        return self._render()


def bar(total: float, desc: str = "", unit: str = "it", **kw) -> Bar:
    """A :class:`Bar` (use as a context manager, or call ``close()``)."""
    return Bar(total, desc, unit, **kw)


def status(desc: str = "", **kw) -> Status:
    """A :class:`Status` line (use as a context manager, or call ``close()``)."""
    return Status(desc, **kw)


def track(items: Iterable[T], desc: str = "", unit: str = "it", total: float | None = None, **kw) -> Iterator[T]:
    """Iterate ``items`` with a :class:`Bar` over their count (``len(items)`` unless ``total``)."""
    if total is None:
        items = list(items) if not hasattr(items, "__len__") else items
        total = len(items)  # type: ignore[arg-type]
    with Bar(total, desc, unit, **kw) as b:
        for item in items:
            yield item
            b.update(1)


def echo(*values: object, sep: str = " ", end: str = "\n", file: TextIO | None = None, flush: bool = True) -> None:
    """``print`` that does not tear a bar drawn on the terminal (``tqdm.write`` while one is shown)."""
    file = file if file is not None else sys.stdout
    if _active_tty:
        text = sep.join(map(str, values)) + end
        _tqdm.tqdm.write(text[:-1] if text.endswith("\n") else text, file=file, end="\n" if text.endswith("\n") else "")
        file.flush()
    else:
        print(*values, sep=sep, end=end, file=file, flush=flush)


def _shown(path: str | os.PathLike) -> str:
    p = Path(path)
    try:
        text = str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        text = str(p)
    return text + "/" if p.is_dir() and not text.endswith("/") else text


def done(outputs: str | os.PathLike | Iterable[str | os.PathLike] | None, *, note: str = "",
         file: TextIO | None = None) -> str:
    """Print and return the closing ``outputs in: <paths>`` line (stdout; not silenced by ``FG_PROGRESS``).

    Paths under the working directory are shown relative to it, folders with a trailing ``/``;
    ``note`` follows in parentheses, or stands alone when there are no paths (``fgraph bag play``:
    the DDS domain and topics); neither says the results are the lines printed above.
    """
    if outputs is None:
        paths: list = []
    elif isinstance(outputs, (str, os.PathLike)):
        paths = [outputs]
    else:
        paths = list(outputs)
    shown = ", ".join(_shown(p) for p in paths)
    if note:
        shown = f"{shown} ({note})" if shown else note
    line = f"outputs in: {shown or '(no files: the results are printed above)'}"
    echo(line, file=file)
    return line
