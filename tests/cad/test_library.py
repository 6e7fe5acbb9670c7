import numpy as np
import pytest
from scipy.spatial import cKDTree

from sketch2pose.cad.library import list_assemblies, load_assembly
from sketch2pose.errors import ProblemError
from sketch2pose.geometry.poses import transform_points


def test_the_bundled_library():
    seen, unseen, multi = (list_assemblies(s) for s in ("seen", "unseen", "multi"))
    assert len(seen) == 10 and len(unseen) == 2
    table = load_assembly("table")
    assert table.steps[0] == "top" and sum(n.startswith("leg") for n in table.steps) == 4
    assert any(len({p.source for p in load_assembly(m).parts}) >= 4 for m in multi)
    sizes = [max(p.size for p in load_assembly(n).parts) / min(p.size for p in load_assembly(n).parts) for n in seen + unseen]
    assert max(sizes) < 4.0  # parts of similar size, as the thesis asks


@pytest.mark.parametrize("name", list_assemblies())
def test_declared_symmetries_hold(name):
    for part in load_assembly(name).parts:
        pts = part.mesh.sample(800, seed=0) if hasattr(part.mesh, "sample") else part.mesh.vertices
        tree = cKDTree(part.mesh.sample(20000, seed=1))
        for S in part.symmetry.transforms(continuous_steps=12)[1:]:
            d = tree.query(transform_points(S, pts))[0]
            assert np.percentile(d, 99) < 0.02 * part.size, (part.name, part.symmetry)


def test_unknown_assembly_lists_choices():
    with pytest.raises(ProblemError, match="valid choices: .*plate_peg"):
        load_assembly("no_such_thing")


def test_fastened_parts_are_read_and_checked(tmp_path):
    import shutil

    from sketch2pose.cad.library import load_assembly_file

    assert load_assembly("gearbox").fastened == ("housing", "shaft")  # bolted down, ring-held: not modelled
    assert load_assembly("table").fastened == ()
    src = load_assembly("gearbox").root
    shutil.copytree(src, tmp_path / "g")
    path = tmp_path / "g" / "assembly.yaml"
    for bad, what in (("[base]", "not a part after the base"), ("[lid]", "not a part after the base"), ("housing", "a list")):
        path.write_text((src / "assembly.yaml").read_text().replace("fastened: [housing, shaft]", f"fastened: {bad}"))
        with pytest.raises(ProblemError, match=what):
            load_assembly_file(path)
