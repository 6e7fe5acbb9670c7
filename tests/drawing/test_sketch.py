import cv2
import numpy as np
import pytest

from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.sketch import load_sketch
from sketch2pose.errors import SketchError
from sketch2pose.geometry.camera import CameraSpec
from tests.datasets import FREECAD


def _drawing(width=2, size=224):
    img = np.full((size, size), 255, np.uint8)
    cv2.rectangle(img, (40, 50), (180, 170), 0, width)
    cv2.line(img, (40, 50), (180, 170), 0, width, cv2.LINE_AA)
    return img


def test_formats_and_bit_depths_agree(tmp_path):
    ref = load_sketch(_drawing())
    variants = {
        "a.png": _drawing(),
        "b.jpg": _drawing(),
        "c.bmp": _drawing(),
        "d16.png": (_drawing().astype(np.uint16) * 257),
        "e_rgb.png": np.repeat(_drawing()[..., None], 3, 2),
    }
    rgba = np.zeros((224, 224, 4), np.uint8)
    rgba[..., 3] = 255 - _drawing()  # black lines on a transparent page
    variants["f_alpha.png"] = rgba
    for name, img in variants.items():
        path = tmp_path / name
        cv2.imwrite(str(path), img)
        s = load_sketch(path)
        assert chamfer_distance(s.centre_lines, ref.centre_lines) < 0.5, name
        assert set(np.unique(s.image)) == {0, 255}


def test_svg_and_freecad_png_agree():
    png = load_sketch(FREECAD / "sketches" / "goal_00.png")
    svg = load_sketch(FREECAD / "sketches" / "goal_00.svg", CameraSpec(units_per_px=0.7))
    assert svg.size == (224, 224)
    assert chamfer_distance(png.centre_lines, svg.centre_lines) < 0.5


def test_inverted_thick_thin_and_antialiased_compare_alike():
    ref = load_sketch(_drawing(1))
    inverted = load_sketch(255 - _drawing(1))
    thick = load_sketch(_drawing(5))
    blurred = load_sketch(cv2.GaussianBlur(_drawing(2), (5, 5), 1.2))
    for s in (inverted, thick, blurred):
        assert chamfer_distance(s.centre_lines, ref.centre_lines) < 0.6
        assert abs(int(s.lines.sum()) - int(ref.lines.sum())) < 0.15 * ref.lines.sum()


def test_resize_is_consistent_with_the_camera():
    s = load_sketch(_drawing())
    small = s.resized(64)
    assert small.size == (64, 64)
    back = small.resized(224)
    assert chamfer_distance(back.centre_lines, s.centre_lines) < 2.0


def test_bad_sketches(tmp_path):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((224, 224), 255, np.uint8))
    with pytest.raises(SketchError, match="blank"):
        load_sketch(blank)
    with pytest.raises(SketchError, match="blank"):
        load_sketch(np.zeros((50, 50), np.uint8))
    fake = tmp_path / "fake.png"
    fake.write_text("not an image")
    with pytest.raises(SketchError, match="not a readable image"):
        load_sketch(fake)
    with pytest.raises(SketchError, match="not found"):
        load_sketch(tmp_path / "missing.png")
    (tmp_path / "x.gif").write_bytes(b"GIF89a")
    with pytest.raises(SketchError, match="valid choices"):
        load_sketch(tmp_path / "x.gif")
    wrong = tmp_path / "wrong.png"
    cv2.imwrite(str(wrong), _drawing(size=200))
    with pytest.raises(SketchError, match="image_size"):
        load_sketch(wrong, CameraSpec(image_size=(224, 224)))


def test_specks_are_removed_and_dashes_kept():
    img = np.full((224, 224), 255, np.uint8)
    cv2.line(img, (20, 40), (200, 40), 0, 2)
    for c in range(20, 200, 7):  # a dashed line: 4 px on, 3 off, 1 px wide
        cv2.line(img, (c, 120), (c + 3, 120), 0, 1)
    clean = load_sketch(img)
    noisy = img.copy()
    rng = np.random.default_rng(0)
    r, c = rng.integers(150, 220, 40), rng.integers(0, 224, 40)
    keep = (np.abs(r[:, None] - r[None]) + np.abs(c[:, None] - c[None]) > 2).sum(1) == 39  # lone dots
    noisy[r[keep], c[keep]] = 0
    assert np.array_equal(load_sketch(noisy).lines, clean.lines)
    assert clean.centre_lines[118:123].sum() >= 0.5 * 26 * 4  # the dashes survive
    dots = np.full((224, 224), 255, np.uint8)
    dots[r[keep], c[keep]] = 0
    with pytest.raises(SketchError, match="isolated dots"):
        load_sketch(dots)


def test_a_header_claiming_a_huge_image_is_refused_before_decoding(tmp_path):
    import struct
    import zlib

    import pytest

    from sketch2pose.drawing.sketch import load_sketch
    from sketch2pose.errors import SketchError

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    for side, match in ((20000, "more pixels|Mpx"), (9000, "Mpx a sketch may have")):
        header = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
        png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")
        (tmp_path / "huge.png").write_bytes(png)
        with pytest.raises(SketchError, match=match):
            load_sketch(tmp_path / "huge.png")
