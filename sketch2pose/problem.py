"""Problem files (PROBLEM.md): parts, the camera of the drawings and one sketch per step."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sketch2pose import schema
from sketch2pose.cad.parts import Part, cad_options, check_units, load_part
from sketch2pose.drawing.page import check_dpi, load_page_sketch
from sketch2pose.drawing.sketch import Sketch, load_sketch
from sketch2pose.errors import CameraError, PageError, ProblemError, Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import as_pose
from sketch2pose.geometry.symmetry import Symmetry, detect_symmetry

REQUIRED = ("units", "camera", "parts", "steps")


@dataclass(frozen=True)
class Step:
    """One part a manual step adds, with the sketch showing every part so far plus those the step adds.

    A file's step that adds several parts (`"adds": [a, b, c]`) is read as that many Steps in
    the order given, one part each, sharing the sketch: the parts after this one (`pending`)
    are in the sketch but not yet placed.

    Attributes:
        sketch: the drawing's file (an image, an SVG, or a PDF / TIFF of pages).
        adds: the part it adds.
        page: 1-based page of a PDF or TIFF (None: the first).
        crop: (x0, y0, x1, y1) [px of the page as read] the drawing lies in (None: the whole
            file, or the one drawing found on the page when the camera names no image_size).
        dpi: resolution a PDF page or an SVG's physical units are rendered at [px per inch].
    """

    sketch: Path
    adds: str
    page: int | None = None
    crop: tuple[int, int, int, int] | None = None
    dpi: float | None = None
    group: int | None = None  # the step's index in the file (None: the Step's own index)
    together: tuple[str, ...] = ()  # every part the file's step adds, in order (empty: this one alone)

    @property
    def pending(self) -> tuple[str, ...]:
        """The parts of the same file step after this one: drawn in its sketch, not yet placed."""
        return self.together[self.together.index(self.adds) + 1 :] if self.adds in self.together else ()

    @property
    def on_page(self) -> bool:
        """Whether the drawing is read as a page (page, crop or dpi given, or a PDF / TIFF)."""
        paged = self.sketch.suffix.lower() in (".pdf", ".tif", ".tiff")
        return paged or self.page is not None or self.crop is not None or self.dpi is not None


@dataclass(frozen=True, eq=False)
class SubAssembly:
    """A group built on its own and joined to the main assembly as one rigid body.

    Its steps add parts to its base, drawn in the problem's view directions wherever the group
    lies (each step's centre, and scale where the camera leaves it, fitted); a main step that
    adds the group's `name` joins the whole group, solved as one body.

    Attributes:
        name: the group's name (a main step's `adds`).
        base: the part the group is built on.
        T_group_base: (4, 4) the base's pose in the group's frame [units] (default identity).
        steps: the group's steps, in order.
    """

    name: str
    base: str
    T_group_base: np.ndarray
    steps: tuple[Step, ...]

    @property
    def members(self) -> tuple[str, ...]:
        return (self.base, *(s.adds for s in self.steps))


@dataclass(frozen=True, eq=False)
class Problem:
    """A parsed problem file.

    Attributes:
        path: the problem file.
        units: unit of meshes, poses and units_per_px.
        camera: the drawings' camera.
        parts: every part, in file order.
        known: name -> T_world_part of the parts already placed.
        steps: steps in assembly order.
        camera_unknown: camera keys the file left out ("units_per_px", "center_world",
            "image_size"): each step's camera is then fitted from the drawing of the parts
            placed before it, at the size of the step's sketch (`step_camera`).
        hidden_lines: whether the drawings show hidden lines (`"style": {"hidden_lines": ...}`);
            None: told per step from the placed parts' hidden lines, found in the sketch or not.
        subassemblies: the groups built on their own, each joined by a step that adds its name.
    """

    path: Path
    units: str
    camera: CameraSpec
    parts: tuple[Part, ...]
    known: dict[str, np.ndarray]
    steps: tuple[Step, ...]
    camera_unknown: tuple[str, ...] = ()
    hidden_lines: bool | None = None
    subassemblies: tuple[SubAssembly, ...] = ()

    def group(self, name: str) -> SubAssembly | None:
        """The sub-assembly of that name, or None."""
        return next((g for g in self.subassemblies if g.name == name), None)

    def group_problem(self, group: SubAssembly) -> Problem:
        """The group's own problem: its members, its base placed in its frame, its steps; the
        centre of each drawing fitted (the group is drawn wherever it lies on its page)."""
        unknown = tuple(k for k in FITTED_KEYS if k in self.camera_unknown or k == "center_world")
        members = tuple(self.part(n) for n in group.members)
        return replace(self, parts=members, known={group.base: group.T_group_base}, steps=group.steps,
                       camera_unknown=unknown, subassemblies=())  # fmt: skip

    def part(self, name: str) -> Part:
        return next(p for p in self.parts if p.name == name)

    def load_sketch(self, k: int) -> Sketch:
        """Step k's sketch: the file at the camera's image_size, or, when the camera names none
        or the step is a page, its crop or the one drawing found on the page (working size)."""
        step = self.steps[k]
        sized = "image_size" not in self.camera_unknown
        if sized and not step.on_page:
            return load_sketch(step.sketch, self.camera)
        # A page several steps name without a crop holds their drawings, in reading order.
        sharing = list(dict.fromkeys(_group(j, s) for j, s in enumerate(self.steps) if s.crop is None and _same_page(s, step)))
        nth = sharing.index(_group(k, step)) if step.crop is None else 0
        of = len(sharing) if step.crop is None else 1
        return load_page_sketch(step.sketch, step.page, step.crop, step.dpi, self.camera.image_size if sized else None, nth, of)

    def step_camera(self, sketch: Sketch) -> CameraSpec:
        """The camera of a step's sketch as far as the file gives it: its image_size (from the
        sketch when the file names none) and, given units_per_px of the page's pixels, that
        scale at the sketch's working size; the keys in `camera_unknown` are to be fitted."""
        if "image_size" not in self.camera_unknown:
            return self.camera
        return replace(self.camera, image_size=sketch.size, units_per_px=self.camera.units_per_px / sketch.scale)


OPTIONAL = ("base_sketch", "name", "description", "style", "subassemblies")
GROUP_KEYS, GROUP_OPTIONAL = ("name", "base", "steps"), ("base_pose",)
PART_KEYS, STEP_KEYS = ("name", "mesh", "pose", "symmetry", "solid", "tolerance"), ("sketch", "adds")
STEP_OPTIONAL = ("page", "crop", "dpi")
# Camera keys a file may leave out: fitted per step (image_size: each step's sketch's own).
FITTED_KEYS = ("units_per_px", "center_world", "image_size")
MAX_PARTS = 1000  # an assembly manual of more parts is split into sub-assemblies
# A part drawn more than this many image sizes across, or under MIN_PART_PX, means units_per_px
# is not in the problem's units (and would ask the renderer for that many line samples).
MAX_PART_IMAGES, MIN_PART_PX = 100.0, 2.0


def _read(path: Path, what: str = "problem file") -> dict:
    return schema.read_mapping(path, what, ProblemError)


def _check_scale(camera: CameraSpec, parts: list[Part], units: str, path: Path) -> None:
    longest = max(camera.image_size)
    for part in parts:
        px = part.size / camera.units_per_px
        if px > MAX_PART_IMAGES * longest or px < MIN_PART_PX:
            raise CameraError(
                f"{path}: at camera.units_per_px {camera.units_per_px:g} {units} part '{part.name}' ({part.size:.4g} {units} "
                f"across) is drawn {px:.3g} px across on a {longest} px image; units_per_px must be in the problem's units "
                f"('{units}') per pixel"
            )


def load_problem(path: str | Path, *, check_sketches: bool = True) -> Problem:
    """Read and validate a problem file (JSON, or YAML with the same keys; see docs/problem_format.md)."""
    path = Path(path)
    data = schema.mapping(_read(path), str(path), ProblemError, required=REQUIRED, optional=OPTIONAL)
    units = check_units(data["units"])
    cam_spec = data["camera"]
    unscaled = tuple(k for k in FITTED_KEYS if isinstance(cam_spec, dict) and k not in cam_spec)
    if unscaled:
        # Fitted at solve time from the drawing of the placed parts (sketch2pose.drawing.camera_fit);
        # image_size comes from each step's sketch. Placeholders until then.
        cam_spec = {"units_per_px": 1.0, "center_world": [0.0, 0.0, 0.0], "image_size": [224, 224], **cam_spec}
    try:
        camera = CameraSpec.from_dict(cam_spec)
    except CameraError as exc:
        raise CameraError(f"{path}: {exc}") from None
    specs = schema.sequence(
        data["parts"], f"{path}: parts", ProblemError, what="parts {name, mesh[, pose, symmetry]}", max_len=MAX_PARTS
    )
    parts, known = [], {}
    for i, spec in enumerate(specs):
        where = f"{path}: parts[{i}]"
        spec = schema.mapping(spec, where, ProblemError, required=PART_KEYS[:2], optional=PART_KEYS[2:])
        name = schema.string(spec["name"], f"{where}.name", ProblemError, max_len=200)
        if any(p.name == name for p in parts):
            raise ProblemError(f"part name '{name}' appears twice in {path}")
        mesh = schema.relative_file(spec["mesh"], f"{where}.mesh", ProblemError, path.parent)
        try:
            part = load_part(mesh, units, name, Symmetry.from_dict(spec.get("symmetry")), **cad_options(spec, where, units))
            if "symmetry" not in spec:
                # Not declared: found from the mesh (declare "none" to switch this off).
                part = replace(part, symmetry=detect_symmetry(part.mesh))
        except Sketch2PoseError as exc:
            raise type(exc)(f"part '{name}' of {path}: {exc}") from None
        parts.append(part)
        if spec.get("pose") is not None:
            known[name] = as_pose(spec["pose"], f"pose of part '{name}' in {path}")
    if not set(unscaled) & {"units_per_px", "image_size"}:
        _check_scale(camera, parts, units, path)
    names = [p.name for p in parts]
    groups, taken = _read_groups(data.get("subassemblies"), path, names, known)
    steps_spec = schema.sequence(data["steps"], f"{path}: steps", ProblemError, what="steps {sketch, adds}", max_len=MAX_PARTS)
    steps = _read_steps(steps_spec, f"{path}: steps", path, names + [g.name for g in groups], known, taken)
    joined = {s.adds for s in steps}
    lonely = [g.name for g in groups if g.name not in joined]
    if lonely:
        raise ProblemError(f"{path}: subassembly '{lonely[0]}' is never joined; add a step that adds it")
    if check_sketches:
        # Existence, readability, size, page and crop, with the sketch modules' errors (once all
        # steps are read: a page that several name holds as many drawings).
        every = Problem(path, units, camera, (), {}, tuple(steps), unscaled)
        scaled = "image_size" in unscaled and "units_per_px" not in unscaled
        for g in groups:
            _check_sketches(replace(every, steps=g.steps), f"{path}: subassembly '{g.name}'", parts if scaled else None)
        _check_sketches(every, str(path), parts if scaled else None)
    if not known:
        raise ProblemError(f"no part of {path} has a pose: the base part must be placed (give it a 'pose')")
    return Problem(path, units, camera, tuple(parts), known, tuple(steps), unscaled, _style(data.get("style"), path), groups)


def _check_sketches(every: Problem, where: str, parts: list[Part] | None) -> None:
    """Every step's sketch read once (existence, readability, size, page and crop), and, given
    `parts`, the scale a page's drawing implies checked against them."""
    steps = every.steps
    for j, step in enumerate(steps):
        if j and steps[j - 1].group == step.group and step.group is not None:
            continue  # the parts of one step share its sketch
        try:
            drawn = every.load_sketch(j)
        except PageError as exc:
            raise PageError(f"{where}: steps[{step.group if step.group is not None else j}]: {exc}") from None
        if parts is not None:
            _check_scale(every.step_camera(drawn), parts, every.units, every.path)


def _read_steps(specs: list, where0: str, path: Path, names: list[str], known: dict, taken: list[Step]) -> tuple[Step, ...]:
    """The Steps of a list of step mappings (a step adding several parts: a Step each)."""
    steps: list[Step] = []
    for k, st in enumerate(specs):
        where = f"{where0}[{k}]"
        st = schema.mapping(st, where, ProblemError, required=STEP_KEYS, optional=STEP_OPTIONAL)
        together = _step_parts(st["adds"], where, names, known, [*taken, *steps])
        sketch = schema.relative_file(st["sketch"], f"{where}.sketch", ProblemError, path.parent)
        page = None if st.get("page") is None else schema.integer(st["page"], f"{where}.page", PageError, lo=1, hi=10**5)
        crop = st.get("crop")
        if crop is not None and not (isinstance(crop, list) and len(crop) == 4):
            raise PageError(f"{where}.crop must be 4 integers [x0, y0, x1, y1] in px of the page, got {crop!r}"[:300])
        dpi = check_dpi(st["dpi"], f"{where}.dpi") if st.get("dpi") is not None else None
        for name in together:
            group = together if len(together) > 1 else ()
            steps.append(Step(sketch, name, page, None if crop is None else tuple(crop), dpi, k, group))
    return tuple(steps)


def _read_groups(spec, path: Path, names: list[str], known: dict) -> tuple[tuple[SubAssembly, ...], list[Step]]:
    """The problem's sub-assemblies, and every Step they take (their parts are theirs alone)."""
    if spec is None:
        return (), []
    what = "subassemblies {name, base, steps}"
    specs = schema.sequence(spec, f"{path}: subassemblies", ProblemError, what=what, max_len=MAX_PARTS)
    groups: list[SubAssembly] = []
    taken: list[Step] = []
    for i, g in enumerate(specs):
        where = f"{path}: subassemblies[{i}]"
        g = schema.mapping(g, where, ProblemError, required=GROUP_KEYS, optional=GROUP_OPTIONAL)
        name = schema.string(g["name"], f"{where}.name", ProblemError, max_len=200)
        if name in names or any(x.name == name for x in groups):
            raise ProblemError(f"{where}: the name '{name}' is taken (by a part or another subassembly); give it its own")
        base = g["base"]
        if not isinstance(base, str) or base not in names:
            raise ProblemError(f"{where} has base {base!r}, which is not listed in 'parts' ({', '.join(names)})"[:300])
        if base in known or any(s.adds == base for s in taken) or any(x.base == base for x in groups):
            raise ProblemError(
                f"{where}: base '{base}' already has a pose or belongs to another group; a base is its group's own"
            )
        T = np.eye(4) if g.get("base_pose") is None else as_pose(g["base_pose"], f"{where}.base_pose")
        spec_steps = schema.sequence(g["steps"], f"{where}.steps", ProblemError, what="steps {sketch, adds}", max_len=MAX_PARTS)
        bases = [Step(Path(), x.base) for x in groups] + [Step(Path(), base)]  # a base is added by no step
        steps = _read_steps(spec_steps, f"{where}.steps", path, names, known, [*taken, *bases])
        groups.append(SubAssembly(name, base, T, steps))
        taken += [*steps, Step(Path(), base)]
    return tuple(groups), taken


def _style(style, path: Path) -> bool | None:
    """The drawings' `style`: {"hidden_lines": true | false} (left out: told from the drawings)."""
    if style is None:
        return None
    style = schema.mapping(style, f"{path}: style", ProblemError, optional=("hidden_lines",))
    value = style.get("hidden_lines")
    if value is not None and not isinstance(value, bool):
        raise ProblemError(f"{path}: style.hidden_lines must be true or false, got {value!r}"[:300])
    return value


def _group(k: int, step: Step) -> int:
    """The file's step a Step belongs to (a step adding several parts is one)."""
    return step.group if step.group is not None else k


def _same_page(a: Step, b: Step) -> bool:
    return a.sketch.resolve() == b.sketch.resolve() and (a.page or 1) == (b.page or 1)


def _step_parts(adds, where: str, names: list[str], known: dict, steps: list[Step]) -> tuple[str, ...]:
    """The parts a file step adds (`adds`: a name, or a list of names), checked: each listed in
    'parts', without a pose, not added by an earlier step, once."""
    listed = [adds] if isinstance(adds, str) else adds
    if not isinstance(listed, list) or not listed or len(listed) > MAX_PARTS:
        raise ProblemError(f"{where}.adds must be a part name or a non-empty list of part names, got {adds!r}"[:300])
    for name in listed:
        if not isinstance(name, str) or name not in names:
            raise ProblemError(f"{where} adds part {name!r}, which is not listed in 'parts' ({', '.join(names)})"[:300])
        if name in known:
            raise ProblemError(f"{where} adds part '{name}', which already has a pose")
        earlier = next((s.group if s.group is not None else j for j, s in enumerate(steps) if s.adds == name), None)
        if earlier is not None:
            raise ProblemError(f"{where} adds part '{name}', which step {earlier} already adds; each part is added once")
        if listed.count(name) > 1:
            raise ProblemError(f"{where} adds part '{name}' twice; each part is added once")
    return tuple(listed)


def load_poses(path: str | Path) -> dict[str, np.ndarray]:
    """Read {"poses": {name: 4x4}} (truth files, or poses to draw); other top-level keys are allowed (notes)."""
    path = Path(path)
    data = _read(path, "poses file")
    if "poses" not in data or not isinstance(data["poses"], dict):
        raise ProblemError(f'poses file {path} must hold {{"poses": {{name: 4x4}}}}')
    bad = [k for k in data["poses"] if not isinstance(k, str)]
    if bad:
        raise ProblemError(f"poses file {path}: part names must be strings, got {bad[0]!r}")
    return {k: as_pose(v, f"pose of '{k}' in {path}") for k, v in data["poses"].items()}
