"""The README of tests/data/freecad_pairs, written by scripts/make_freecad_pairs.py from its manifest."""

from __future__ import annotations

from pathlib import Path

README = """# freecad_pairs: {n_pairs} part assemblies modelled and drawn by FreeCAD, not by this project

Modelled and projected with FreeCAD {freecad} (OCC {occ}) Part and TechDraw by
`scripts/make_freecad_pairs.py` (shapes in `scripts/freecad_shapes.py`, projection and rasteriser in
`scripts/freecad_draw.py`), with

    {command}

None of the shapes is one of this project's own parts (`sketch2pose/cad/designs.py`, `partgen.py`).
The solver is scored on them by `benchmarks/freecad_pairs.py`. Units: mm.

| pair | class | split | parts (base first) | triangles | mm/px at 224 | seated fill |
|---|---|---|---|---|---|---|
{table}

Split by pair, half of each shape class drawn under the seed: **tuned** ({tuned}) may be looked at
while the solver is worked on; **held_out** ({held_out}) is for checking it afterwards.

## What is in a pair's folder

- `parts/NAME.step`, `parts/NAME.stl`: the part; local origin = its bounding-box centre (the design
  frame translated, axes kept); STEP exact, STL tessellated (0.05 mm, 0.2 rad) and watertight.
- `sketches/GOAL_SIZE_hidden.png`, `..._visible.png`: the goal drawn at SIZE = 224 or 448 px, with
  hidden lines dashed, or visible lines only; 1-bit black on white.
- `problems/GOAL_SIZE_{{hidden,visible}}_{{stl,step}}.json`: the problem file (docs/problem_format.md):
  the full camera, the base at identity, the moved part by its STL or, in the `_step` variant, every
  part by its STEP file.
- `problems/GOAL.truth.json`: `{{"poses": {{part: 4x4}}}}`, and `goal` (how the pose was made) and
  `symmetry` (the designed symmetry, in the part's frame) for scoring.

Goals (the base at identity, so the world frame is the base's local frame; "size" is the moved part's
bounding-box diagonal): `seated` (assembled); `exploded_near`, `exploded_far` (moved out along the
insertion axis by 0.5 and 1.2 sizes); `lifted` (out by 4-10 % of a size); `tilted` (turned 8-20 deg
about a random axis across the insertion axis through its centre, then lifted in steps of 0.02 sizes
until it touches nothing); `off_axis` (shifted 0.3-0.8 sizes across the axis, lifted 0.1-0.4 sizes and
further until clear, spun freely). Spins about the seat's axis are drawn from what the seat allows
(free for round fits, the key's one position, the bolt circle's quarter turns, a hinge's -160..160
deg, half turns of symmetric blocks), the saddle also slides +-30 mm along its rail. Every goal is
checked with FreeCAD booleans: a pose whose common volume with a placed part exceeds 1e-6 of the
part's volume (at least 0.001 mm^3) is drawn again. The triple `base_shaft_collar` has goals of the
shaft (`shaft_*`, base placed), of the collar (`collar_*`, base and seated shaft placed) and two-step
problems (`both_*`: step 0 the shaft goal of the same kind, step 1 the collar placed relative to it).

Drawing: `TechDraw.projectEx` (exact hidden-line removal, OCC HLRBRep) of the posed solids as one
compound, with the pre-rotation of benchmarks/render.py so that TechDraw's frame for (1,1,1) is the
camera's. Visible sharp and outline edges (V, VO) solid {vis} px wide at 224 px, hidden ones (H, HO)
dashed {dash_on} on / {dash_off} off, {hid} px wide; widths and dashes scale with the size; smooth
(fillet tangent), seam and iso lines are not drawn. Lines are drawn anti-aliased on a 4x finer
canvas, averaged down and thresholded at 40 % ink. Camera: isometric, view_dir (1,1,1)/sqrt3,
screen_right (-1,1,0)/sqrt2, screen_up (-1,-1,2)/sqrt6, one camera per pair and size for all its
goals: the seated assembly spans 70 % of the image unless the union of the goals would then span over
94 % (then 94 %), centred on that union ("seated fill" above: the seated drawing's larger side over
the image side). `manifest.json` lists every problem with its pair, stage, goal kind, size, hidden,
parts format, class and split, and per pair the parts, cameras, fills and each goal's parameters
(spin, slide, lift, tilt, shift, rejected draws, lift steps, the accepted common volume).

Counts: {n_problems} problems ({n_goals} goals x 2 sizes x with/without hidden lines x STL/STEP), {n_png}
drawings. Provenance: modelled and projected with FreeCAD {freecad} Part and TechDraw by
scripts/make_freecad_pairs.py (seed {seed}); deterministic under the seed (the STEP timestamps are
fixed). Licence: distributed with the project under its licence (MIT); FreeCAD itself (LGPL 2+) is
not redistributed here.
"""


def write_readme(out: Path, manifest: dict) -> None:
    rows = []
    for name, p in manifest["pairs"].items():
        seated = "seated" if "seated" in p["fill_of_image"] else f"{p['moved'][-1]}_seated"
        tris = ", ".join(str(v["triangles"]) for v in p["parts"].values())
        rows.append(
            f"| {name} | {p['class']} | {p['split']} | {', '.join(p['parts'])} | {tris} | "
            f"{p['camera_224']['units_per_px']:.3f} | {p['fill_of_image'][seated]:.2f} |"
        )
    st = manifest["style"]
    n_goals = sum(len(p["goals"]) for p in manifest["pairs"].values())
    text = README.format(
        n_pairs=len(manifest["pairs"]),
        freecad=manifest["freecad"],
        occ=manifest["occ"],
        command=manifest["made_by"],
        table="\n".join(rows),
        tuned=", ".join(manifest["split"]["tuned"]),
        held_out=", ".join(manifest["split"]["held_out"]),
        vis=st["visible_px"],
        hid=st["hidden_px"],
        dash_on=st["dash_px"][0],
        dash_off=st["dash_px"][1],
        n_problems=len(manifest["problems"]),
        n_goals=n_goals,
        n_png=len(list(out.glob("*/sketches/*.png"))),
        seed=manifest["seed"],
    )
    (out / "README.md").write_text(text)
