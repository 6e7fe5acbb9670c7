"""A fuzz case of the command line, and the runner that says what `sketch2pose.cli.main` made of it.

The CLI promises that bad input ends in one line `sketch2pose: error: ...` on stderr and exit
status 2, or succeeds; never a Python traceback, never a hang. A `Case` is plain data (files to
write into a fresh folder and an argv with "{d}" for that folder), so that hypothesis can print and
replay it and the long profile (benchmarks/fuzz.py) can hand it to a worker process. `run_case`
calls `main` in-process, because a fresh interpreter per case would spend seconds importing torch
and mujoco, under a SIGALRM watchdog, and `classify` sorts the outcome into ok / clean / traceback /
hang. The strategies that build cases live in the family modules (see tests/fuzz/families.py).
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import re
import shlex
import shutil
import signal
import tempfile
import threading
import time
import traceback
import warnings
import zipfile
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIRS = ("sketch2pose", "robot_sim")
CASE_TIMEOUT_S = 60.0  # a case still running after this is a hang
SOLVE_TIMEOUT_FACTOR = 3.0  # `solve` cases get 3 x that
SLOW_S = 20.0  # a case that took longer is reported as slow (it finished)
KINDS = ("ok", "clean", "traceback", "hang", "crash")
# main's own message: the whole of stderr, one line.
ERROR_LINE = re.compile(r"^sketch2pose: error: ")
# argparse's: the usage, then `<prog>: error: ...`, where prog names the subcommand if there is one.
USAGE_ERROR_LINE = re.compile(r"^sketch2pose(?: [\w-]+)?: error: ")

# A file to write: ("bytes", data) | ("copy", repo path) | ("truncate", repo path, n bytes) |
# ("zip", repo path of a zip, ((member, bytes | int prefix length of the original | ("zeros", n) | None to drop), ...)) |
# ("dir",)
FileSpec = tuple


@dataclass(frozen=True, repr=False)
class Case:
    """One fuzz input: files, a command line, and whether the input is known to be bad.

    Attributes:
        family: the input family (a key of FAMILIES).
        what: what was changed from the valid input: the minimal reproduction, in words.
        argv: the command line after `sketch2pose`; "{d}" stands for the case folder.
        files: (path in the case folder, FileSpec) pairs.
        expect_error: True where the input is bad, so that success means it was accepted
            unchecked; None where the mutation may or may not leave a valid input.
        cwd: the working directory, relative to the case folder (made empty).
    """

    family: str
    what: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, FileSpec], ...] = ()
    expect_error: bool | None = True
    cwd: str = "cwd"

    def __repr__(self) -> str:
        # Not the file contents: a model zip or a 50 MB member would drown hypothesis's report.
        return f"Case({self.family!r}, {self.what!r}, {self.command()!r}, expect_error={self.expect_error})"

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:  # hypothesis's printer would list the dataclass fields
        printer.text(repr(self))

    def materialise(self, folder: Path) -> list[str]:
        """Write the files under `folder`; the argv with {d} replaced."""
        folder = Path(folder)
        (folder / self.cwd).mkdir(parents=True, exist_ok=True)
        for rel, spec in self.files:
            write_spec(folder / rel, spec)
        return [a.replace("{d}", str(folder)) for a in self.argv]

    def command(self) -> str:
        """The command line, quoted for a shell, {d} kept (short enough for a report)."""
        return "sketch2pose " + " ".join(shlex.quote(a if len(a) < 200 else a[:200] + "...") for a in self.argv)


def make_case(family: str, what: str, argv: tuple[str, ...], files: dict[str, FileSpec], expect: bool | None) -> Case:
    """A Case with its files sorted by path, so that equal inputs make equal (deduplicable) cases."""
    return Case(family, what, tuple(argv), tuple(sorted(files.items())), expect)


def write_spec(path: Path, spec: FileSpec) -> None:
    """Write one FileSpec at `path` (parent folders made)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    kind = spec[0]
    if kind == "dir":
        path.mkdir(parents=True, exist_ok=True)
    elif kind == "bytes":
        path.write_bytes(spec[1])
    elif kind == "copy":
        shutil.copyfile(ROOT / spec[1], path)
    elif kind == "truncate":
        path.write_bytes((ROOT / spec[1]).read_bytes()[: spec[2]])
    elif kind == "zip":
        edits = dict(spec[2])
        # Stored, not deflated: compressing the 6 MB policy per case would cost more than running it.
        with zipfile.ZipFile(ROOT / spec[1]) as src, zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as dst:
            for name in src.namelist():
                if name not in edits:
                    dst.writestr(name, src.read(name))
                elif isinstance(edits[name], int):
                    dst.writestr(name, src.read(name)[: edits[name]])
                elif isinstance(edits[name], tuple):  # ("zeros", n): kept small in the case, large on disk
                    dst.writestr(name, b"\0" * edits[name][1], compress_type=zipfile.ZIP_DEFLATED)
                elif edits[name] is not None:
                    dst.writestr(name, edits[name])
            for name, data in edits.items():
                if name not in src.namelist() and isinstance(data, bytes):
                    dst.writestr(name, data)
    else:
        raise ValueError(f"unknown file spec {kind!r}")


# -- classifying ---------------------------------------------------------------------------------------
class CaseTimeout(BaseException):
    """Raised by the watchdog; a BaseException so that the package's `except Exception` lets it through."""


@dataclass
class Outcome:
    """What `main` did with one case.

    Attributes:
        kind: "ok" (exit 0 or 1), "clean" (exit 2 and a one-line `sketch2pose: error:` message, or
            argparse's usage and one error line), "traceback" (an exception escaped main, or exit 2
            with any other stderr, or a traceback printed), "hang" (past the timeout), "crash" (the
            worker process died).
        rc: the exit status (None when an exception escaped).
        seconds: wall time.
        exc_type: the exception's type, or a label of what was wrong with the message.
        message: the error line, or the exception's message (first line, shortened).
        frame: the innermost frame inside sketch2pose/ or robot_sim/ ("path:line (function)") of an
            exception that escaped: where the package let it out (for a hang: where it was stopped).
        where: the innermost frame of all (often in numpy, trimesh, yaml, ...).
        tail: the end of the formatted traceback (or of stderr).
    """

    kind: str
    rc: int | None
    seconds: float
    exc_type: str | None = None
    message: str = ""
    frame: str | None = None
    where: str | None = None
    tail: str = ""

    @property
    def root_cause(self) -> str:
        """Outcomes that share it share a cause: the exception type and the package frame."""
        if self.kind in ("ok", "clean"):
            return self.kind
        if self.frame is None:
            # No package frame (a message problem, a killed worker): the message's shape tells them apart.
            shape = re.sub(r"\b[0-9]+\b", "N", self.message)[:70]
            return f"{self.kind}: {self.exc_type}: {shape}"
        return f"{self.kind}: {self.exc_type} at {self.frame}"

    def report(self) -> str:
        head = f"{self.kind} ({self.exc_type}) at {self.frame} [innermost: {self.where}]: {self.message}"
        return head + ("\n" + self.tail if self.tail else "")


def outcome_dict(case: Case, out: Outcome) -> dict:
    """One case and its outcome as JSON-ready data."""
    return {"family": case.family, "what": case.what, "command": case.command(), "expect_error": case.expect_error,
            **asdict(out), "root_cause": out.root_cause}  # fmt: skip


def _package_path(filename: str) -> str | None:
    try:
        rel = Path(filename).resolve().relative_to(ROOT)
    except ValueError:
        return None
    return rel.as_posix() if rel.parts and rel.parts[0] in PACKAGE_DIRS else None


def _short_path(filename: str) -> str:
    rel = _package_path(filename)
    if rel:
        return rel
    parts = Path(filename).parts
    return "/".join(parts[parts.index("site-packages") + 1 :]) if "site-packages" in parts else filename


def _frames(exc: BaseException) -> tuple[str | None, str | None]:
    tb = traceback.extract_tb(exc.__traceback__)
    pkg = [f for f in tb if _package_path(f.filename)]
    frame = f"{_package_path(pkg[-1].filename)}:{pkg[-1].lineno} ({pkg[-1].name})" if pkg else None
    where = f"{_short_path(tb[-1].filename)}:{tb[-1].lineno} ({tb[-1].name})" if tb else None
    return frame, where


def _first_line(text: str, limit: int = 300) -> str:
    line = next((s for s in str(text).splitlines() if s.strip()), "")
    return line if len(line) <= limit else line[:limit] + "..."


def _is_usage_error(lines: list[str]) -> bool:
    """argparse's refusal: `usage: ...` (wrapped onto indented lines), then one `<prog>: error:` line."""
    if len(lines) < 2 or not lines[0].startswith("usage: ") or not USAGE_ERROR_LINE.match(lines[-1]):
        return False
    return all(s[:1].isspace() for s in lines[1:-1])


def classify(rc: object, stderr: str, exc: BaseException | None, seconds: float) -> Outcome:
    """Sort one run into the KINDS."""
    if isinstance(exc, CaseTimeout):
        frame, where = _frames(exc)
        tail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))[-4000:]
        return Outcome("hang", None, seconds, "Timeout", f"still running after {seconds:.0f} s", frame, where, tail)
    if exc is not None:
        frame, where = _frames(exc)
        tail = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))[-4000:]
        name = type(exc).__qualname__
        module = type(exc).__module__
        name = name if module in ("builtins", None) else f"{module}.{name}"
        return Outcome("traceback", None, seconds, name, _first_line(str(exc)) or repr(exc)[:300], frame, where, tail)
    lines = [s for s in stderr.splitlines() if s.strip()]
    if "Traceback (most recent call last)" in stderr:
        return Outcome("traceback", rc, seconds, "PrintedTraceback", _first_line(lines[-1] if lines else ""), tail=stderr[-4000:])
    if rc in (0, 1, None):
        return Outcome("ok", int(rc or 0), seconds)
    if rc == 2:
        # Exactly: a blank line or a second line (a message over lines, a log record) breaks the promise.
        every = stderr.splitlines()
        if len(every) == 1 and ERROR_LINE.match(every[0]):
            return Outcome("clean", 2, seconds, message=_first_line(every[0]))
        if _is_usage_error(every):
            return Outcome("clean", 2, seconds, message=_first_line(every[-1]))
        if any(ERROR_LINE.match(s) or USAGE_ERROR_LINE.match(s) for s in lines):
            message = _first_line(" | ".join(lines))
            return Outcome("traceback", 2, seconds, "NotOneLine", message, tail=stderr[-4000:])
        message = _first_line(lines[-1] if lines else "(empty stderr)")
        return Outcome("traceback", 2, seconds, "NoErrorLine", message, tail=stderr[-4000:])
    return Outcome("traceback", rc if isinstance(rc, int) else None, seconds, "BadExitStatus", f"exit status {rc!r}")


# -- running -------------------------------------------------------------------------------------------
def _alarm(signum: int, frame: object) -> None:
    raise CaseTimeout


def run_case(argv: Iterable[str], cwd: str | Path, timeout_s: float = CASE_TIMEOUT_S) -> Outcome:
    """Call `main(argv)` in this process from `cwd`, stdout and stderr captured, under a watchdog.

    The watchdog is SIGALRM, so it needs the main thread (elsewhere cases run without one); it
    cannot interrupt a C call that never returns to Python, which is what the benchmark's worker
    processes are for."""
    import sketch2pose.cli as cli

    out, err = io.StringIO(), io.StringIO()
    handlers, level = logging.root.handlers[:], logging.root.level
    old_cwd = os.getcwd()
    watch = threading.current_thread() is threading.main_thread()
    old_handler = signal.signal(signal.SIGALRM, _alarm) if watch else None
    rc: object = None
    exc: BaseException | None = None
    t0 = time.perf_counter()
    try:
        if watch:
            signal.setitimer(signal.ITIMER_REAL, timeout_s)
        try:
            os.chdir(cwd)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the package's warnings are not errors; keep stderr to messages
                rc = cli.main(list(argv))
        except SystemExit as e:  # argparse: 2 on a usage error, 0 after --help
            if e.code is None or isinstance(e.code, int):
                rc = e.code or 0
            else:
                err.write(str(e.code) + "\n")
                rc = 1
        except KeyboardInterrupt:
            raise
        except BaseException as e:
            exc = e
        finally:
            if watch:
                signal.setitimer(signal.ITIMER_REAL, 0)
    except CaseTimeout as e:  # fired in the narrow window after main returned
        exc = e
    finally:
        if watch:
            signal.signal(signal.SIGALRM, old_handler)
        os.chdir(old_cwd)
        # main's logging.basicConfig would otherwise keep writing into this case's captured stderr.
        logging.root.handlers[:] = handlers
        logging.root.setLevel(level)
    return classify(rc, err.getvalue(), exc, time.perf_counter() - t0)


def case_timeout(case: Case, timeout_s: float = CASE_TIMEOUT_S) -> float:
    """The watchdog's limit for `case`: SOLVE_TIMEOUT_FACTOR x for `solve`, whose valid runs take
    15-50 s here (more with both cores busy), so that a slow solve is not taken for a hang."""
    return timeout_s * (SOLVE_TIMEOUT_FACTOR if case.argv[:1] == ("solve",) else 1.0)


def run(case: Case, timeout_s: float = CASE_TIMEOUT_S, keep: Path | None = None) -> Outcome:
    """Write `case` into a fresh temporary folder (or `keep`), run it, remove the folder."""
    folder = Path(tempfile.mkdtemp(prefix=f"fuzz_{case.family}_")) if keep is None else Path(keep)
    try:
        argv = case.materialise(folder)
        out = run_case(argv, folder / case.cwd, case_timeout(case, timeout_s))
        # Messages name the case folder: "{d}" groups the same message from different cases.
        out.message, out.tail = (x.replace(str(folder), "{d}") for x in (out.message, out.tail))
        return out
    finally:
        if keep is None:
            shutil.rmtree(folder, ignore_errors=True)
