"""The solved assembly as a STEP file (AP214, millimetres), written by OpenCASCADE (cadquery-ocp).

One assembly product, one component per part at its solved pose, each named after the part.
A part read from a STEP file goes in as its exact BREP, taken from that file again by the same
solid name the reader gave it; a mesh part (STL, OBJ, PLY, or a STEP solid that cannot be found
again) goes in as a faceted solid, one planar face per triangle. The reader is in the same
module (`read_step_placements`), so that a written file is checked the way a CAD program reads it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sketch2pose.cad.decimate import decimate
from sketch2pose.cad.parts import Part, cad_solid_placement
from sketch2pose.cad.step import CAD_FORMATS
from sketch2pose.errors import MeshError, Sketch2PoseError

MM_PER_UNIT = {"mm": 1.0, "m": 1000.0}
# A prototype found again in its STEP file must lie where the part's mesh lies: its bounding
# box within this share of the part's size (a tessellation's chord is far smaller).
BOX_TOLERANCE = 0.01
# Above this many triangles a faceted part keeps one face a triangle (merging costs seconds).
UNIFY_MAX_TRIANGLES = 50_000
# A finer mesh goes in coarsened to about this many (vertex clustering, `cad.decimate`): a
# vendor's 300k-triangle part would make a STEP file of hundreds of MB.
FACETED_MAX_TRIANGLES = 20_000


@dataclass(frozen=True)
class Leaf:
    """A simple shape of a STEP file's assembly tree.

    Attributes:
        name: its product name (the name `sketch2pose.cad.step.read_cad` gives the solid).
        shape: the prototype shape, in its own frame [mm].
        T_file_leaf: (4, 4) where the file places it [mm].
    """

    name: str
    shape: object
    T_file_leaf: np.ndarray


def _quiet() -> None:
    """OpenCASCADE's transfer statistics off stdout (a command's output is its own)."""
    from OCP.Message import Message

    messenger = Message.DefaultMessenger_s()
    for printer in list(messenger.Printers()):
        messenger.RemovePrinter(printer)


def _name(label) -> str:
    from OCP.TDataStd import TDataStd_Name

    attr = TDataStd_Name()
    return attr.Get().ToExtString() if label.FindAttribute(TDataStd_Name.GetID_s(), attr) else ""


def _matrix(trsf) -> np.ndarray:
    T = np.eye(4)
    for i in range(3):
        for j in range(4):
            T[i, j] = trsf.Value(i + 1, j + 1)
    return T


def _trsf(T: np.ndarray):
    from OCP.gp import gp_Trsf

    t = gp_Trsf()
    t.SetValues(*[float(T[i, j]) for i in range(3) for j in range(4)])
    return t


def _read_document(path: Path):
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document

    _quiet()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    if reader.ReadFile(str(path)) != IFSelect_RetDone or not reader.Transfer(doc):
        raise MeshError(f"OpenCASCADE could not read {path} as STEP; expected a valid STEP file")
    return doc


def step_leaves(path: str | Path) -> list[Leaf]:
    """Every simple shape of a STEP file, depth first in file order, with its placement [mm]."""
    from OCP.collections import Sequence_TDF_Label
    from OCP.TDF import TDF_Label
    from OCP.XCAFDoc import XCAFDoc_DocumentTool
    from OCP.XCAFDoc import XCAFDoc_ShapeTool as Tool

    doc = _read_document(Path(path))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    out: list[Leaf] = []

    def walk(label, T: np.ndarray, name: str) -> None:
        if not Tool.IsAssembly_s(label):
            out.append(Leaf(_name(label) or name, Tool.GetShape_s(label), T))
            return
        components = Sequence_TDF_Label()
        Tool.GetComponents_s(label, components, False)
        for i in range(1, components.Length() + 1):
            c = components.Value(i)
            ref = TDF_Label()
            Tool.GetReferredShape_s(c, ref)
            walk(ref, T @ _matrix(Tool.GetLocation_s(c).Transformation()), _name(c))

    free = Sequence_TDF_Label()
    tool.GetFreeShapes(free)
    for i in range(1, free.Length() + 1):
        walk(free.Value(i), np.eye(4), _name(free.Value(i)))
    return out


def read_step_placements(path: str | Path, units: str = "mm") -> dict[str, np.ndarray]:
    """Component name -> T_file_component [units] of a STEP assembly's top level, as OpenCASCADE
    reads it (double precision, the file's own unit converted)."""
    from OCP.collections import Sequence_TDF_Label
    from OCP.TDF import TDF_Label
    from OCP.XCAFDoc import XCAFDoc_DocumentTool
    from OCP.XCAFDoc import XCAFDoc_ShapeTool as Tool

    doc = _read_document(Path(path))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    free = Sequence_TDF_Label()
    tool.GetFreeShapes(free)
    out: dict[str, np.ndarray] = {}
    for i in range(1, free.Length() + 1):
        components = Sequence_TDF_Label()
        Tool.GetComponents_s(free.Value(i), components, False)
        for k in range(1, components.Length() + 1):
            c = components.Value(k)
            ref = TDF_Label()
            Tool.GetReferredShape_s(c, ref)
            T = _matrix(Tool.GetLocation_s(c).Transformation())
            T[:3, 3] /= MM_PER_UNIT[units]
            out[_name(c) or _name(ref)] = T
    return out


def _bounds_mm(shape) -> np.ndarray:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    box.SetGap(0.0)
    return np.array([box.CornerMin().Coord(), box.CornerMax().Coord()])


def exact_shape(part: Part, leaves_of: dict[Path, list[Leaf]]):
    """The part's exact BREP in its own frame [mm], found again in its STEP file; None where it
    is not found there as the mesh says it is."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform

    if part.source is None or Path(part.source).suffix.lower() not in CAD_FORMATS:
        return None
    source = Path(part.source)
    if source not in leaves_of:
        leaves_of[source] = step_leaves(source)
    leaves = leaves_of[source]
    if part.solid is None or len(leaves) == 1:
        found = leaves if len(leaves) == 1 else []
    else:
        # The reader names the n-th solid of a repeated name "name_n".
        base, _, n = part.solid.rpartition("_")
        same = [leaf for leaf in leaves if leaf.name == part.solid]
        if not same and n.isdigit():
            same = [leaf for leaf in leaves if leaf.name == base][int(n) - 1 : int(n)]
        found = same[:1]
    if not found:
        return None
    leaf = found[0]
    mm = MM_PER_UNIT[part.units]
    T_file_part = cad_solid_placement(part).copy()
    T_file_part[:3, 3] *= mm
    M = np.linalg.inv(T_file_part) @ leaf.T_file_leaf  # the prototype's frame in the part's
    shape = leaf.shape
    if not np.allclose(M, np.eye(4), atol=1e-4):
        shape = BRepBuilderAPI_Transform(leaf.shape, _trsf(M), True).Shape()
    want = np.asarray(part.mesh.bounds) * mm
    size = float(np.linalg.norm(want[1] - want[0]))
    if np.abs(_bounds_mm(shape) - want).max() > BOX_TOLERANCE * size:
        return None
    return shape


def faceted_shape(part: Part):
    """The part's mesh as a solid of planar triangular faces in its own frame [mm] (coarsened to
    about FACETED_MAX_TRIANGLES where finer)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeShapeOnMesh
    from OCP.gp import gp_Pnt
    from OCP.Poly import Poly_Triangle, Poly_Triangulation
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Shell, TopoDS_Solid

    mesh = part.mesh if len(part.mesh.faces) <= FACETED_MAX_TRIANGLES else decimate(part.mesh, FACETED_MAX_TRIANGLES)
    v = np.asarray(mesh.vertices, float) * MM_PER_UNIT[part.units]
    f = np.asarray(mesh.faces, int) + 1
    tri = Poly_Triangulation(len(v), len(f), False)
    for i, p in enumerate(v.tolist(), 1):
        tri.SetNode(i, gp_Pnt(*p))
    for i, (a, b, c) in enumerate(f.tolist(), 1):
        tri.SetTriangle(i, Poly_Triangle(a, b, c))
    build = BRepBuilderAPI_MakeShapeOnMesh(tri)
    build.Build()
    builder, shell, solid = BRep_Builder(), TopoDS_Shell(), TopoDS_Solid()
    builder.MakeShell(shell)
    faces = TopExp_Explorer(build.Shape(), TopAbs_FACE)
    while faces.More():
        builder.Add(shell, TopoDS.Face(faces.Current()))
        faces.Next()
    builder.MakeSolid(solid)
    builder.Add(solid, shell)
    if len(f) > UNIFY_MAX_TRIANGLES:
        return solid
    # Coplanar triangles merged into one face each: a box comes out with six faces, as CAD draws it.
    unify = ShapeUpgrade_UnifySameDomain(solid, True, True, True)
    unify.Build()
    return unify.Shape()


def write_assembly_step(
    parts: list[Part], T_world_parts: dict[str, np.ndarray], out: str | Path, name: str = "assembly"
) -> dict[str, str]:
    """Write the parts at their poses as one STEP assembly; returns part -> "brep" or "faceted".

    Args:
        parts: the parts, in assembly order.
        T_world_parts: part name -> (4, 4) pose [the part's units].
        out: the .step file; written whole or not at all.
        name: the assembly product's name.
    """
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_AsIs
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    _quiet()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlOcaf"))
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    root = tool.NewShape()
    TDataStd_Name.Set_s(root, TCollection_ExtendedString(name))
    how: dict[str, str] = {}
    leaves: dict[Path, list[Leaf]] = {}
    for part in parts:
        shape = exact_shape(part, leaves)
        how[part.name] = "faceted" if shape is None else "brep"
        if shape is None:
            shape = faceted_shape(part)
        proto = tool.AddShape(shape, False, False)
        TDataStd_Name.Set_s(proto, TCollection_ExtendedString(part.name))
        T = np.array(T_world_parts[part.name], float)
        T[:3, 3] *= MM_PER_UNIT[part.units]
        component = tool.AddComponent(root, proto, TopLoc_Location(_trsf(T)))
        TDataStd_Name.Set_s(component, TCollection_ExtendedString(part.name))
    tool.UpdateAssemblies()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    Interface_Static.SetCVal_s("write.step.unit", "MM")
    writer = STEPCAFControl_Writer()
    writer.SetNameMode(True)
    if not writer.Transfer(doc, STEPControl_AsIs):
        raise Sketch2PoseError(f"OpenCASCADE could not make a STEP assembly of {', '.join(how)}")
    out = Path(out)
    tmp = out.with_name(out.name + ".part")
    if writer.Write(str(tmp)) != IFSelect_RetDone:
        raise Sketch2PoseError(f"OpenCASCADE could not write {out}")
    os.replace(tmp, out)
    return how
