"""The package's shape: no import circle, no private name across modules, layers in order, small modules."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sketch2pose", "robot_sim")
# Pipeline order: a layer imports only the layers before it (and itself).
LAYERS = (
    "errors", "progress", "schema", "outputs", "distributed", "geometry", "cad", "drawing", "problem", "export", "envs", "agents",
    "training", "solver", "experiments",
)  # fmt: skip
TOP_LEVEL = ("cli", "solve_cli", "demo", "__init__", "__main__")  # orchestration: may import any layer
MAX_LINES = 400


def modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = f
    return out


def imports(name: str, path: Path, known: set[str]) -> list[tuple[str, list[str]]]:
    """(module imported, names taken from it) of every import in the file, at any depth
    (an import inside a function still ties the two modules together)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.split(".")[0] in PACKAGES]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.split(".")[0] in PACKAGES:
            names = [a.name for a in node.names]
            # `from pkg import sub` imports the submodule pkg.sub
            subs = [f"{node.module}.{n}" for n in names if f"{node.module}.{n}" in known]
            out += [(s, []) for s in subs] or [(node.module, names)]
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: {m for m, _ in imports(name, path, known) if m in known and m != name} for name, path in mods.items()}


def test_the_packages_have_no_import_circle():
    g = graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for m in sorted(g[n]):
            if state.get(m) == 1:
                circle = [*stack[stack.index(m) :], m]
                pytest.fail("import circle: " + " -> ".join(circle))
            if m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n)


def test_no_private_name_is_imported_from_another_module():
    mods = modules()
    bad = [
        f"{name}: from {mod} import {n}"
        for name, path in mods.items()
        for mod, names in imports(name, path, set(mods))
        for n in names
        if n.startswith("_") and not n.startswith("__")
    ]
    assert not bad, bad


def layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "sketch2pose" and len(parts) > 1 else None


def test_layers_import_only_the_layers_before_them():
    bad = []
    for name, deps in graph().items():
        mine = layer(name)
        if mine is None or mine in TOP_LEVEL:
            continue
        for d in deps:
            theirs = layer(d)
            if (
                d.startswith("robot_sim")
                or theirs in TOP_LEVEL
                or (theirs is not None and LAYERS.index(theirs) > LAYERS.index(mine))
            ):
                bad.append(f"{name} -> {d}")
    assert not bad, bad


def test_robot_sim_reads_sketch2pose_never_the_reverse_below_the_cli():
    g = graph()
    bad = [
        f"{n} -> {d}" for n, deps in g.items() if layer(n) not in (*TOP_LEVEL, None) for d in deps if d.startswith("robot_sim")
    ]
    assert not bad, bad


def test_every_layer_is_a_subpackage_and_modules_stay_small():
    for sub in LAYERS:
        if sub not in ("errors", "progress", "schema", "outputs", "problem"):
            assert (ROOT / "sketch2pose" / sub / "__init__.py").is_file(), sub
    big = {n: len(p.read_text().splitlines()) for n, p in modules().items() if len(p.read_text().splitlines()) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"


def test_nothing_reads_a_sibling_folder_of_the_repository():
    """The repository stands alone: no tracked text file points at the team's folder beside it."""
    import subprocess

    sibling = "/".join(("..", "shared"))  # spelled apart so that this file does not match itself
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    bad = []
    for f in files:
        path = ROOT / f
        if path.suffix in (".py", ".md", ".ipynb", ".sh", ".toml", ".yaml", ".json", ".cfg", "") and path.is_file():
            text = path.read_text(errors="ignore")
            if sibling in text:
                bad.append(f)
    assert not bad, bad
