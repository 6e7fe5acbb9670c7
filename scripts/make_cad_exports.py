"""Make tests/data/cad_exports with FreeCAD (0.20: `apt-get install freecad`; run with the system
python3, not the venv): CAD exports by another program for the STEP reader's tests.

  plate_peg.step   an assembly (App::Part) of the FreeCAD sample's plate and peg, the peg at the
                   pose of goal_00.truth.json: the reader must split it into both parts and poses
  wedge.step/.stl  a block with a 12 deg slope, a 4 mm fillet and a hole: its slope edge is sharp
                   but below the mesh path's 30 deg test, its fillet's edges are tangent
  wedge_edges.json points sampled along every sharp edge of the wedge (FreeCAD's own BREP: the
                   two faces' normals differ at the edge) [mm]
  face.step        a lone rectangular face, no solid: must be refused
  shaft_support.step  three loose solids (no App::Part): a block with a 12.4 mm bore, a 12 mm
                   shaft through it and a collar on top, turned 30 deg: the CAD flow
                   import -> render -> solve -> demo on one multi-solid file

Run: python3 scripts/make_cad_exports.py
"""

import json
import sys
from pathlib import Path

sys.path.append("/usr/lib/freecad/lib")
import FreeCAD
import Import
import Mesh
import Part

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "tests" / "data" / "freecad_sample"
OUT = ROOT / "tests" / "data" / "cad_exports"


def sharp_edge_points(shape, step_mm: float = 1.0) -> list[list[float]]:
    """Points along each edge where its two faces meet at an angle (> 1 deg) [mm]."""
    pts = []
    for edge in shape.Edges:
        faces = shape.ancestorsOfType(edge, Part.Face)
        if len(faces) != 2:
            continue
        mid = edge.valueAt(0.5 * (edge.FirstParameter + edge.LastParameter))
        n = []
        for f in faces:
            u, v = f.Surface.parameter(mid)
            nf = f.normalAt(u, v)
            n.append(nf)
        if n[0].getAngle(n[1]) < 0.0175:
            continue
        count = max(2, int(edge.Length / step_mm))
        pts += [list(p) for p in edge.discretize(count)]
    return pts


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    doc = FreeCAD.newDocument("exports")
    T = json.loads((SAMPLE / "problems" / "goal_00.truth.json").read_text())["poses"]["peg"]
    assembly = doc.addObject("App::Part", "plate_peg")
    plate = doc.addObject("Part::Feature", "plate")
    plate.Shape = Part.read(str(SAMPLE / "parts" / "plate.step"))
    peg = doc.addObject("Part::Feature", "peg")
    peg.Shape = Part.read(str(SAMPLE / "parts" / "peg.step"))
    peg.Placement = FreeCAD.Placement(FreeCAD.Matrix(*[x for row in T for x in row]))
    assembly.addObject(plate)
    assembly.addObject(peg)

    block = Part.makeBox(40, 30, 12, FreeCAD.Vector(-20, -15, -6))
    cut = Part.makeBox(60, 40, 20, FreeCAD.Vector(-30, -20, 0))
    cut.rotate(FreeCAD.Vector(-20, 0, 2), FreeCAD.Vector(0, 1, 0), -12)  # a 12 deg slope from x = -20
    wedge_shape = block.cut(cut)
    vertical = [e for e in wedge_shape.Edges if abs(e.tangentAt(e.FirstParameter).z) > 0.99 and e.Vertexes[0].X > 19]
    wedge_shape = wedge_shape.makeFillet(4.0, vertical[:1])
    hole = Part.makeCylinder(5, 40, FreeCAD.Vector(-8, 0, -20))
    wedge_shape = wedge_shape.cut(hole)
    wedge = doc.addObject("Part::Feature", "wedge")
    wedge.Shape = wedge_shape
    support = []
    shapes = {
        "block": Part.makeBox(60, 40, 20).cut(Part.makeCylinder(6.2, 20, FreeCAD.Vector(30, 20, 0))),
        "shaft": Part.makeCylinder(6, 60),
        "collar": Part.makeCylinder(12, 8).cut(Part.makeCylinder(6.1, 8)),
    }
    placements = {
        "block": FreeCAD.Placement(),
        "shaft": FreeCAD.Placement(FreeCAD.Vector(30, 20, -10), FreeCAD.Rotation()),
        "collar": FreeCAD.Placement(FreeCAD.Vector(30, 20, 20), FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), 30)),
    }
    for name, shape in shapes.items():
        obj = doc.addObject("Part::Feature", name)
        obj.Shape, obj.Placement = shape, placements[name]
        support.append(obj)
    face = doc.addObject("Part::Feature", "face")
    face.Shape = Part.makePlane(10, 20)
    doc.recompute()

    Import.export([assembly], str(OUT / "plate_peg.step"))
    Import.export([wedge], str(OUT / "wedge.step"))
    Import.export([face], str(OUT / "face.step"))
    Import.export(support, str(OUT / "shaft_support.step"))
    mesh = Mesh.Mesh(wedge_shape.tessellate(0.01))
    mesh.write(str(OUT / "wedge.stl"))
    (OUT / "wedge_edges.json").write_text(json.dumps({"units": "mm", "points": sharp_edge_points(wedge_shape)}))
    print(f"wrote {sorted(p.name for p in OUT.iterdir())} with FreeCAD {'.'.join(FreeCAD.Version()[:3])}")


if __name__ == "__main__":
    main()
