"""Where commands write: outputs never overwrite inputs, nor files the command did not write.

Each command that writes into a folder records the files it wrote in that folder's
`.sketch2pose-outputs.json` (file name -> command). A later run may replace a file listed there
for the same command (rerunning a command refreshes its outputs); any other existing file is
replaced only with `--force`, and an input of the run (problem, mesh, sketch, poses, model) is
never replaced, `--force` or not. The checks run before any work starts, so a bad `--out` is
found in a second, not after a solve.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from sketch2pose.errors import Sketch2PoseError

MANIFEST = ".sketch2pose-outputs.json"


class OutputError(Sketch2PoseError):
    """An output path would overwrite an input or an unrelated file, or cannot be written."""


def _resolved(paths: Iterable[Path | str | None]) -> set[Path]:
    return {Path(p).resolve() for p in paths if p is not None}


def _manifest(folder: Path) -> dict[str, str]:
    f = folder / MANIFEST
    try:
        data = json.loads(f.read_text()) if f.is_file() else {}
    except (OSError, ValueError):
        return {}
    files = data.get("files") if isinstance(data, dict) else None
    return {str(k): str(v) for k, v in files.items()} if isinstance(files, dict) else {}


@dataclass
class Outputs:
    """The files one command run may write, checked before it starts (`claim`), recorded after (`record`).

    Attributes:
        command: the command's name ("solve", "render", ...), recorded beside each file.
        inputs: every input of the run; none of them may be written.
        force: replace existing files the command did not write.
    """

    command: str
    inputs: Iterable[Path | str | None] = ()
    force: bool = False
    _inputs: set[Path] = field(init=False, repr=False)
    _claimed: list[Path] = field(init=False, default_factory=list, repr=False)
    _folders: dict[Path, set[str]] = field(init=False, default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._inputs = _resolved(self.inputs)

    def folder(self, folder: Path, *, empty_or_ours: bool = False) -> Path:
        """Check (and create) an output folder. `empty_or_ours`: the command writes files it cannot
        name in advance, so the folder must be new, empty, or written by this command before."""
        folder = Path(folder)
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"output folder {folder} is an existing file; name a folder")
        if folder.resolve() in self._inputs:
            raise OutputError(f"output folder {folder} is an input of this run; name another folder")
        if empty_or_ours and folder.is_dir():
            ours = _manifest(folder)
            foreign = sorted(p.name for p in folder.iterdir() if p.name != MANIFEST and ours.get(p.name) != self.command)
            if foreign and not self.force:
                raise OutputError(
                    f"output folder {folder} already holds files that `sketch2pose {self.command}` did not write "
                    f"({', '.join(foreign[:3])}{', ...' if len(foreign) > 3 else ''}); name a new folder, or give --force "
                    "to write there anyway"
                )
            self._folders[folder] = set(foreign)
        elif empty_or_ours:
            self._folders[folder] = set()
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create output folder {folder}: {exc.strerror or exc}") from None
        return folder

    def claim(self, path: Path | str) -> Path:
        """Check that `path` may be written by this run; raises OutputError saying why not."""
        path = Path(path)
        if path.exists() and path.is_dir():
            raise OutputError(f"output {path} is an existing folder; name a file")
        if path.resolve() in self._inputs:
            raise OutputError(f"output {path} is an input of this run; writing it would destroy the input. Name another file")
        if path.exists() and not self.force and _manifest(path.parent).get(path.name) != self.command:
            raise OutputError(
                f"output {path} exists and was not written by `sketch2pose {self.command}`; "
                "name another file, or give --force to replace it"
            )
        if path.parent.exists() and not path.parent.is_dir():
            raise OutputError(f"cannot write {path}: {path.parent} is a file, not a folder")
        self._claimed.append(path)
        return path

    def record(self) -> None:
        """Add what this run wrote to the folders' manifests: every claimed file that exists, and
        every entry of a `folder(..., empty_or_ours=True)` except those that were there and not ours."""
        by_folder: dict[Path, set[str]] = {}
        for p in self._claimed:
            if p.exists():
                by_folder.setdefault(p.parent, set()).add(p.name)
        for folder, foreign in self._folders.items():
            names = {p.name for p in folder.iterdir() if p.name != MANIFEST and p.name not in foreign}
            by_folder.setdefault(folder, set()).update(names)
        for folder, names in by_folder.items():
            files = {**_manifest(folder), **dict.fromkeys(sorted(names), self.command)}
            tmp = folder / (MANIFEST + ".tmp")
            tmp.write_text(json.dumps({"files": dict(sorted(files.items()))}, indent=1))
            os.replace(tmp, folder / MANIFEST)
