"""Structured documents (JSON and YAML) for the fuzz families: values that json and yaml cannot
write (1e400, a 5000-digit number, nesting 5000 deep), a pool of values of the wrong type, size or
finiteness, random edits anywhere in a document, and `Edit`s, the targeted edits that the problem,
poses and config families draw from.

Shared here because the problem, assembly, poses and training-config families all mutate a valid
document the same way; the family modules hold only their own tables of edits.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import yaml
from hypothesis import strategies as st


@dataclass(frozen=True)
class Raw:
    """A value written verbatim into a JSON or YAML text (1e400, a 5000-digit number, deep nesting)."""

    json: str
    yaml: str
    label: str

    def __repr__(self) -> str:
        return f"<{self.label}>"


DEEP = 5000
HUGE = b"0" * 5000
RAW_VALUES = (
    Raw("1e400", "1.0e+400", "1e400"),
    Raw("-1e400", "-1.0e+400", "-1e400"),
    Raw("1" + "0" * 5000, "1" + "0" * 5000, "a 5001-digit integer"),
    Raw("[" * DEEP + "]" * DEEP, "[" * DEEP + "]" * DEEP, f"lists nested {DEEP} deep"),
    Raw('{"a": ' * DEEP + "1" + "}" * DEEP, "{a: " * DEEP + "1" + "}" * DEEP, f"mappings nested {DEEP} deep"),
)


def encode(doc: Any, fmt: str = "json") -> bytes:
    """`doc` as JSON (NaN and Infinity allowed, as Python writes them) or YAML, Raw values verbatim."""
    raws: dict[str, Raw] = {}

    def sub(x: Any) -> Any:
        if isinstance(x, Raw):
            key = f"zzraw{len(raws)}zz"
            raws[key] = x
            return key
        if isinstance(x, dict):
            return {k: sub(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [sub(v) for v in x]
        return x

    plain = sub(doc)
    if fmt == "json":
        text = json.dumps(plain, indent=1)
        for key, r in raws.items():
            text = text.replace(f'"{key}"', r.json)
    else:
        text = yaml.safe_dump(plain, sort_keys=False, default_flow_style=None, allow_unicode=True, width=4096)
        for key, r in raws.items():
            text = text.replace(key, r.yaml)
    return text.encode("utf-8")


def _paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


def _get(doc: Any, path: tuple) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def put_at(doc: Any, path: tuple, value: Any) -> None:
    """Set the value at `path` (keys and list indices) in `doc`, in place."""
    _get(doc, path[:-1])[path[-1]] = value


def _drop(doc: Any, path: tuple) -> None:
    del _get(doc, path[:-1])[path[-1]]


def _fmt_path(path: tuple) -> str:
    s = ""
    for k in path:
        s += f"[{k}]" if isinstance(k, int) else (f".{k}" if s else str(k))
    return s or "(top)"


def short(value: Any, limit: int = 50) -> str:
    """`value`'s repr cut to `limit` characters, for a case's description."""
    r = repr(value)
    return r if len(r) <= limit else r[:limit] + "..."


WEIRD_SCALARS = (
    None,
    True,
    False,
    0,
    -1,
    1,
    2,
    0.5,
    -0.7,
    1e-12,
    1e308,
    -1e308,
    float("nan"),
    float("inf"),
    float("-inf"),
    10**30,
    -(2**63),
    "",
    "x",
    "mm",
    "none",
    "..",
    "/",
    "é",
    "\x00",
    "224",
    "NaN",
)
WEIRD_CONTAINERS = ([], {}, [None], [1, 2], [1, 2, 3], [[1, 2], [3]], {"a": 1}, ["x", "y", "z"], [[[]]])


def weird_values() -> st.SearchStrategy:
    """Values of the wrong type, size or finiteness for any key."""
    return st.one_of(
        st.sampled_from(WEIRD_SCALARS),
        st.sampled_from(WEIRD_CONTAINERS),
        st.sampled_from(RAW_VALUES),
        st.integers(),
        st.floats(),
        st.text(max_size=12),
        st.lists(st.one_of(st.floats(), st.integers(-5, 5), st.none()), max_size=5),
    )


@st.composite
def mutated(draw: st.DrawFn, base: dict, max_ops: int = 3) -> tuple[dict, list[str]]:
    """`base` with 1..max_ops random edits anywhere in it: a key dropped, a value replaced by a
    weird one, an unknown key added, a value wrapped in a list."""
    doc, labels = copy.deepcopy(base), []
    for _ in range(draw(st.integers(1, max_ops))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(("drop", "replace", "replace", "add key", "wrap")))
        if op == "drop":
            _drop(doc, path)
            labels.append(f"drop {_fmt_path(path)}")
        elif op == "replace":
            value = copy.deepcopy(draw(weird_values()))  # a later edit may reach inside it: never share the pool's lists
            put_at(doc, path, value)
            labels.append(f"{_fmt_path(path)} = {short(value)}")
        elif op == "wrap":
            put_at(doc, path, [_get(doc, path)])
            labels.append(f"{_fmt_path(path)} wrapped in a list")
        else:
            maps = [p for p in _paths(doc) if isinstance(_get(doc, p), dict)]
            at = draw(st.sampled_from(maps))
            key = draw(st.sampled_from(("extra", "Units", "parts ", "kind", "pose", "")))
            value = copy.deepcopy(draw(weird_values()))
            _get(doc, at)[key] = value
            labels.append(f"unknown key {_fmt_path((*at, key))!r} = {short(value)}")
    return doc, labels


Edit = tuple[str, Callable[[dict], None], "bool | None"]  # (label, in-place edit, expect_error)


def set_edit(*path: Any, value: Any, expect: bool | None = True, label: str | None = None) -> Edit:
    """The edit that sets `path` to (a copy of) `value`, labelled `path = value` unless `label`."""

    def edit(doc: dict) -> None:
        put_at(doc, path, copy.deepcopy(value))

    return (label or f"{_fmt_path(path)} = {short(value)}", edit, expect)


def drop_edit(*path: Any, expect: bool | None = True) -> Edit:
    """The edit that removes the key or item at `path`."""
    return (f"drop {_fmt_path(path)}", lambda doc: _drop(doc, path), expect)


def custom_edit(label: str, fn: Callable[[dict], None], expect: bool | None = True) -> Edit:
    """An edit of any kind: `fn` changes the document in place."""
    return (label, fn, expect)
