"""Checks of values read from user files: one place that says what a field must be.

Every reader of a user file (problem, poses, assembly, train config) validates its fields here
once, where the input enters, so a bad value is refused with the file and field named rather
than failing deep inside MuJoCo, torch or SB3. Each check raises the `error` class it is given
(a `Sketch2PoseError`), its message naming `where` ("goal.json: camera.image_size").
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sketch2pose.errors import Sketch2PoseError

# Input files are small text (a problem of hundreds of parts is ~100 kB); anything far larger
# is not one and is refused before it is parsed.
MAX_TEXT_FILE_BYTES = 16 * 2**20
# Coordinates (translations, camera centres) beyond this many units are no assembly [units].
MAX_COORDINATE = 1e7
MAX_NAME_BYTES = 255  # a file name component on every common file system


def _fail(error: type[Sketch2PoseError], where: str, expected: str, got: object) -> Sketch2PoseError:
    shown = repr(got)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    return error(f"{where} must be {expected}, got {shown}")


def mapping(
    value: object,
    where: str,
    error: type[Sketch2PoseError],
    *,
    required: Iterable[str] = (),
    optional: Iterable[str] = (),
) -> dict:
    """`value` as a dict with string keys, all `required` present and nothing outside required + optional."""
    required, optional = tuple(required), tuple(optional)
    valid = required + optional
    if not isinstance(value, Mapping):
        raise _fail(error, where, f"a mapping with keys {', '.join(valid)}", value)
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise error(f"{where}: keys must be strings, got {bad[0]!r}")
    missing = [k for k in required if k not in value]
    if missing:
        raise error(f"{where} lacks {', '.join(missing)}; expected keys: {', '.join(valid)}")
    unknown = sorted(k for k in value if k not in valid)
    if unknown:
        raise error(f"{where}: unknown keys {unknown}; valid keys: {', '.join(valid)}")
    return dict(value)


def string(value: object, where: str, error: type[Sketch2PoseError], *, max_len: int = 4096) -> str:
    """A non-empty string of at most `max_len` characters."""
    if not isinstance(value, str) or not value.strip():
        raise _fail(error, where, "a non-empty string", value)
    if len(value) > max_len or "\x00" in value:
        raise error(f"{where} must be a string of at most {max_len} characters without NUL bytes")
    return value


def relative_file(value: object, where: str, error: type[Sketch2PoseError], base: Path) -> Path:
    """A file name (string) resolved against `base`; each path component at most 255 bytes."""
    name = string(value, where, error)
    long = [c for c in Path(name).parts if len(c.encode("utf-8", "surrogateescape")) > MAX_NAME_BYTES]
    if long:
        raise error(f"{where}: the path component {long[0][:40]!r}... is over {MAX_NAME_BYTES} bytes, too long for a file name")
    return base / name


def number(
    value: object,
    where: str,
    error: type[Sketch2PoseError],
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
) -> float:
    """A finite real number (not a bool or a string) in [lo, hi] ((lo, hi] with `lo_open`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(error, where, "a finite number", value)
    x = float(value)
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise _fail(error, where, f"{'>' if lo_open else '>='} {lo:g}", value)
    if hi is not None and x > hi:
        raise _fail(error, where, f"<= {hi:g}", value)
    return x


def integer(value: object, where: str, error: type[Sketch2PoseError], *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (an integral float such as 224.0 is taken; 224.5, True and "224" are not) in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (isinstance(value, float) and not value.is_integer()):
        raise _fail(error, where, "an integer", value)
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        span = f"from {lo} to {hi}" if lo is not None and hi is not None else (f">= {lo}" if lo is not None else f"<= {hi}")
        raise _fail(error, where, f"an integer {span}", value)
    return n


def vector(
    value: object, where: str, error: type[Sketch2PoseError], *, n: int = 3, max_abs: float = MAX_COORDINATE
) -> tuple[float, ...]:
    """`n` finite numbers, each within +-max_abs."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise _fail(error, where, f"a list of {n} numbers", value)
    return tuple(number(x, f"{where}[{i}]", error, lo=-max_abs, hi=max_abs) for i, x in enumerate(value))


def sequence(
    value: object, where: str, error: type[Sketch2PoseError], *, what: str, min_len: int = 1, max_len: int = 10_000
) -> list:
    """A list of `min_len` to `max_len` items (`what` says what an item is)."""
    if not isinstance(value, list):
        raise _fail(error, where, f"a list of {what}", value)
    if not min_len <= len(value) <= max_len:
        raise error(f"{where} must hold {min_len} to {max_len} {what}, got {len(value)}")
    return value


def choice(value: object, where: str, error: type[Sketch2PoseError], valid: Iterable[str]) -> str:
    """One of `valid` (the message lists them)."""
    valid = tuple(valid)
    if not isinstance(value, str) or value not in valid:
        raise error(f"{where}: unknown value {value!r}; valid choices: {', '.join(repr(v) for v in valid)}")
    return value


def read_text(path: Path, what: str, error: type[Sketch2PoseError]) -> str:
    """The UTF-8 text of a small input file; errors for a missing, oversized, unreadable or non-UTF-8 file."""
    try:
        if not path.is_file():
            raise error(f"{what} not found: {path}")
        size = path.stat().st_size
    except OSError as exc:  # e.g. a name longer than the file system allows
        raise error(f"{what} {str(path)[:120]}: cannot be opened ({exc.strerror or exc})") from None
    if size > MAX_TEXT_FILE_BYTES:
        raise error(f"{what} {path} is {size / 2**20:.0f} MiB; a {what} is text of at most {MAX_TEXT_FILE_BYTES // 2**20} MiB")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is not UTF-8 text (byte {exc.start}); save it as UTF-8 JSON or YAML") from None
    except OSError as exc:
        raise error(f"{what} {path} cannot be read: {exc.strerror or exc}") from None


def parse(text: str, path: Path, what: str, error: type[Sketch2PoseError]) -> Any:
    """JSON (a .json name) or YAML (any other) text, read safely; errors name the file and the line."""
    import json

    import yaml

    as_json = path.suffix.lower() == ".json"
    try:
        return json.loads(text) if as_json else yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        raise error(f"{what} {path} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except yaml.YAMLError as exc:
        detail = " ".join(str(exc).split())[:200]
        raise error(f"{what} {path} is not valid YAML: {detail}") from None
    except RecursionError:
        raise error(f"{what} {path} nests too deeply to be a {what}") from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. yaml's huge integers, odd scalars
        raise error(f"{what} {path} could not be read: {exc}") from None


def read_mapping(path: Path, what: str, error: type[Sketch2PoseError]) -> dict:
    """`parse(read_text(path))`, which must be a mapping."""
    data = parse(read_text(path, what, error), path, what, error)
    if not isinstance(data, dict):
        raise error(f"{what} {path} must hold a mapping (keys and values), got {type(data).__name__}")
    return data
