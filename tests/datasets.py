"""Data made by other programs, shipped with the tests (provenance in each folder's README)."""

from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
FREECAD = DATA / "freecad_sample"  # a plate and a peg drawn by FreeCAD's TechDraw
NIST = DATA / "nist_factory"  # real exported meshes of the NIST task board (BSD 3-Clause)
CAD_EXPORTS = DATA / "cad_exports"  # STEP exports by FreeCAD: an assembly, a wedge and its sharp edges, a face
