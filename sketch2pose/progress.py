"""What a long command is doing: bars with an estimate for people, one JSON event a line for machines.

Every command (`sketch2pose ...`, `python -m robot_sim`, `benchmarks/*.py`) takes the same three
switches, set up once by `start` where the command begins:

- default: tqdm bars on stderr (the task, done of total, the estimate), the command's own lines
  on stdout, warnings on stderr;
- `-q`/`--quiet`: no bars, no lines; errors only (on stderr);
- `-v`/`--verbose`: the default plus the library's INFO log lines;
- `--json`: stdout carries events only, one JSON object a line, and nothing else (bars become
  `progress` events, at most one a second per bar; the lines a person would read become
  `message` events; warnings and log lines become events too).

The event schema (`SCHEMA`, every field and kind) is in docs/events.md: every event holds
`schema`, `event` (start, progress, message, warning, log, error, end), `command` and `t`
(seconds since the command started).
"""

from __future__ import annotations

import argparse
import io
import json
import logging
import sys
import time
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, TextIO

from tqdm import tqdm

SCHEMA = "sketch2pose.event/1"
MODES = ("people", "quiet", "events")
EVENT_INTERVAL_S = 1.0  # the fewest seconds between two progress events of one bar


@dataclass
class _Session:
    mode: str = "people"
    command: str = ""
    t0: float = field(default_factory=time.perf_counter)
    stream: TextIO | None = None  # where events go (the real stdout)
    saved: tuple | None = None  # stdout, showwarning, warning filters, log handlers and level before `start`


_session = _Session()


def mode() -> str:
    """The current mode: "people", "quiet" or "events"."""
    return _session.mode


def emit(event: str, **fields: Any) -> None:
    """Write one event (in the events mode; otherwise nothing)."""
    if _session.mode != "events" or _session.stream is None:
        return
    record = {"schema": SCHEMA, "event": event, "command": _session.command, "t": round(time.perf_counter() - _session.t0, 3)}
    _session.stream.write(json.dumps({**record, **fields}, default=str) + "\n")
    _session.stream.flush()


class _Lines(io.TextIOBase):
    """A stdout that turns each printed line into a `message` event."""

    def __init__(self) -> None:
        self._buffer = ""

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self._buffer += text
        *lines, self._buffer = self._buffer.split("\n")
        for line in lines:
            emit("message", text=line)
        return len(text)

    def flush(self) -> None:
        if self._buffer:
            emit("message", text=self._buffer)
            self._buffer = ""


class _EventLog(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        emit("log", level=record.levelname, logger=record.name, text=record.getMessage())


def add_arguments(parser: argparse.ArgumentParser, suppress: bool = False) -> None:
    """-q, -v and --json on `parser` (with `suppress`, defaults left unset, for a subcommand
    whose parent parser holds the same switches)."""
    default = {"default": argparse.SUPPRESS} if suppress else {}
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress, no output but errors", **default)
    parser.add_argument("-v", "--verbose", action="store_true", help="log what is done, step by step", **default)
    parser.add_argument(
        "--json",
        dest="json_events",
        action="store_true",
        help="events on stdout, one JSON object a line (docs/events.md)",
        **default,
    )


def start(command: str, args: argparse.Namespace | None = None, argv: list[str] | None = None, at_exit: bool = False) -> None:
    """Set the mode from the parsed switches and start the command's event log; with `at_exit`
    (a script that ends where it ends), the `end` event is sent when the process exits."""
    quiet, verbose, events = (bool(getattr(args, k, False)) for k in ("quiet", "verbose", "json_events"))
    root = logging.getLogger()
    _session.saved = (sys.stdout, warnings.showwarning, list(warnings.filters), list(root.handlers), root.level)
    if events and not isinstance(sys.stdout, _Lines):
        _session.stream = sys.stdout
        sys.stdout = _Lines()
    elif quiet and not events:
        sys.stdout = open(_devnull(), "w")  # noqa: SIM115 (stdout for the rest of the process)
    _session.mode = "events" if events else "quiet" if quiet else "people"
    _session.command, _session.t0 = command, time.perf_counter()
    if events:
        root.handlers[:] = [_EventLog()]
        warnings.showwarning = lambda message, category, *a, **k: emit("warning", text=str(message), category=category.__name__)
    else:
        if not root.handlers:  # as logging.basicConfig: a host's own handlers (pytest's) stay
            handler = logging.StreamHandler(sys.stderr)
            handler.setFormatter(logging.Formatter("%(levelname)s %(message)s"))
            root.addHandler(handler)
        if quiet:
            warnings.simplefilter("ignore")
    root.setLevel(logging.INFO if verbose else logging.ERROR if quiet else logging.WARNING)
    emit("start", argv=list(sys.argv[1:] if argv is None else argv))
    if at_exit:
        import atexit

        atexit.register(lambda: _session.saved is not None and finish(None))


def finish(exit_status: int | None, error: str | None = None) -> int | None:
    """End the command's event log (an `error` event first where it failed); returns `exit_status`."""
    if error is not None:
        emit("error", text=error, exit_status=exit_status)
    if isinstance(sys.stdout, _Lines):
        sys.stdout.flush()
    emit("end", exit_status=exit_status, seconds=round(time.perf_counter() - _session.t0, 3))
    restore()
    return exit_status


def restore() -> None:
    """Undo `start` (stdout, warnings, logging): a command run inside a longer process leaves it as it was."""
    if _session.saved is None:
        return
    stdout, showwarning, filters, handlers, level = _session.saved
    if sys.stdout is not stdout and not isinstance(sys.stdout, _Lines):
        sys.stdout.close()
    sys.stdout, warnings.showwarning = stdout, showwarning
    warnings.filters[:] = filters
    root = logging.getLogger()
    root.handlers[:] = handlers
    root.setLevel(level)
    _session.saved, _session.mode, _session.stream = None, "people", None


def _devnull() -> str:
    import os

    return os.devnull


class Bar:
    """A progress bar: tqdm for people, `progress` events with --json, nothing with -q.

    Use as tqdm: iterate over it, or `update(n)`; `note(text)` says what is being done now.
    """

    def __init__(
        self, iterable: Iterable | None = None, total: float | None = None, desc: str = "", unit: str = "it",
        enabled: bool = True, **tqdm_kw,
    ):  # fmt: skip
        self.iterable, self.desc, self.unit, self.enabled = iterable, desc, unit, enabled
        self.total = total if total is not None else (len(iterable) if hasattr(iterable, "__len__") else None)  # type: ignore[arg-type]
        self.n: float = 0
        self._t0 = time.perf_counter()
        self._last = -EVENT_INTERVAL_S
        self._note = ""
        self._closed = False
        self._bar = tqdm(total=self.total, desc=desc, unit=unit, disable=not enabled or _session.mode != "people", **tqdm_kw)

    def __iter__(self) -> Iterator:
        assert self.iterable is not None, "a Bar without an iterable is updated, not iterated"
        for x in self.iterable:
            yield x
            self.update(1)
        self.close()

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: float = 1) -> None:
        self.n += n
        self._bar.update(n)
        self._event()

    def set_total(self, total: float | None, bar_format: str | None = None) -> None:
        """The total, once it is known (and the bar's tqdm format to show it with)."""
        self.total = total
        self._bar.total = total
        if bar_format is not None:
            self._bar.bar_format = bar_format
        self._bar.refresh()

    def note(self, text: str) -> None:
        """What is being done now (shown after the bar; in the next progress event)."""
        self._note = text
        self._bar.set_postfix_str(text, refresh=True)
        self._event()

    def _event(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not self.enabled or _session.mode != "events" or (not force and now - self._last < EVENT_INTERVAL_S):
            return
        self._last = now
        elapsed = now - self._t0
        rate = self.n / elapsed if elapsed > 0 and self.n > 0 else None
        eta = (self.total - self.n) / rate if rate and self.total is not None else None
        emit("progress", task=self.desc, done=self.n, total=self.total, unit=self.unit, rate=rate, eta_s=eta, now=self._note)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._event(force=True)
            self._bar.close()
