"""The sketch family: drawings that a problem's step (or `render --overlay`) names, and that
`load_sketch` must refuse or read: random bytes, cut and empty files, PNG headers that claim
billions of pixels on a tiny file (decompression bombs), blank, specked, noisy and wrongly sized
images, other pixel formats and suffixes, broken and valid SVGs, missing files and folders.

Also the sketch and the camera's image_size changed together, to odd sizes and aspect ratios that
pass the size check and reach the drawing code. Built from the sample's goal_01 sketch
(tests/fuzz/inputs.py); `sketch_case` is public because the known root causes
(tests/fuzz/families.py) are stated with it.
"""

from __future__ import annotations

import io
import struct
import zlib
from functools import cache
from typing import Any

from hypothesis import strategies as st

from tests.fuzz.case import ROOT, Case, FileSpec, make_case
from tests.fuzz.documents import encode, short
from tests.fuzz.inputs import SAMPLE, base_problem, render_argv, sample_files, solve_argv


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png_claiming(width: int, height: int, depth: int = 8, colour: int = 2) -> bytes:
    """A tiny PNG whose header claims width x height px (its pixel data is a few bytes)."""
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    idat = _png_chunk(b"IDAT", zlib.compress(b"\0" * 64))
    return b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", ihdr) + idat + _png_chunk(b"IEND", b"")


@cache
def _sketch_png() -> bytes:
    return (ROOT / SAMPLE / "sketches" / "goal_01.png").read_bytes()


def _sketch_image() -> Any:
    import cv2
    import numpy as np

    return cv2.imdecode(np.frombuffer(_sketch_png(), np.uint8), cv2.IMREAD_UNCHANGED)


def _encode_image(img: Any, ext: str = ".png") -> bytes:
    import cv2

    ok, buf = cv2.imencode(ext, img)
    assert ok
    return buf.tobytes()


def _pil_bytes(mode: str) -> bytes:
    import numpy as np
    from PIL import Image

    grey = _sketch_image()
    if mode == "LA":
        img = Image.fromarray(np.stack([grey, np.full_like(grey, 255)], -1), "LA")
    elif mode == "1":
        img = Image.fromarray(grey > 128)
    else:
        img = Image.fromarray(grey).convert(mode)
    buf = io.BytesIO()
    img.save(buf, "PNG")
    return buf.getvalue()


SketchFile = tuple[str, str, "FileSpec | None", "bool | None"]  # (label, suffix, spec or None for no file, expect_error)


@st.composite
def sketch_files(draw: st.DrawFn) -> SketchFile:
    """Bad (and a few odd but valid) drawings."""
    import numpy as np

    kind = draw(
        st.sampled_from(
            (
                "garbage",
                "empty",
                "truncated",
                "claims",
                "blank",
                "wrong size",
                "odd format",
                "specks",
                "noise",
                "svg garbage",
                "svg",
                "other suffix",
                "missing",
            )
        )
    )
    png = _sketch_png()
    if kind == "garbage":
        data = draw(st.binary(min_size=1, max_size=300))
        suffix = draw(st.sampled_from((".png", ".jpg", ".bmp", ".jpeg")))
        return (f"{len(data)} random bytes named {suffix}", suffix, ("bytes", data), True)
    if kind == "empty":
        suffix = draw(st.sampled_from((".png", ".svg", ".jpg")))
        return (f"empty {suffix} file", suffix, ("bytes", b""), True)
    if kind == "truncated":
        n = draw(st.integers(1, len(png) - 1))
        return (f"the sketch PNG cut to {n} of {len(png)} bytes", ".png", ("bytes", png[:n]), None if n > len(png) - 24 else True)
    if kind == "claims":
        w, h = draw(st.sampled_from(((20000, 20000), (100000, 1), (1, 100000), (65535, 65535), (2**31 - 1, 2**31 - 1), (0, 0))))
        depth, colour = draw(st.sampled_from(((8, 2), (8, 0), (16, 6), (1, 0), (3, 2))))
        label = f"a {w}x{h} px PNG header (depth {depth}, colour {colour}) on a tiny file"
        return (label, ".png", ("bytes", png_claiming(w, h, depth, colour)), True)
    if kind == "blank":
        value = draw(st.sampled_from((0, 255, 128)))
        channels = draw(st.sampled_from((1, 3, 4)))
        img = np.full((224, 224, channels) if channels > 1 else (224, 224), value, np.uint8)
        return (f"a blank 224x224 image of value {value}, {channels} channel(s)", ".png", ("bytes", _encode_image(img)), True)
    if kind == "wrong size":
        import cv2

        w, h = draw(st.sampled_from(((1, 1), (223, 224), (224, 225), (112, 112), (448, 448), (8, 8), (224, 1), (4096, 16))))
        img = cv2.resize(_sketch_image(), (w, h), interpolation=cv2.INTER_NEAREST)
        return (f"the sketch resized to {w}x{h} px", ".png", ("bytes", _encode_image(img)), True)
    if kind == "odd format":
        variant = draw(st.sampled_from(("16-bit", "rgba transparent", "rgba", "LA", "P", "1", "inverted", "jpeg", "bmp")))
        img = _sketch_image()
        if variant == "16-bit":
            return ("a 16-bit grey PNG", ".png", ("bytes", _encode_image(img.astype(np.uint16) * 257)), False)
        if variant == "rgba transparent":
            rgba = np.dstack([img, img, img, np.zeros_like(img)])
            return ("an RGBA PNG, fully transparent", ".png", ("bytes", _encode_image(rgba)), True)
        if variant == "rgba":
            rgba = np.dstack([img, img, img, np.full_like(img, 255)])
            return ("an RGBA PNG, opaque", ".png", ("bytes", _encode_image(rgba)), False)
        if variant in ("LA", "P", "1"):
            return (f"a PIL mode {variant} PNG", ".png", ("bytes", _pil_bytes(variant)), False)
        if variant == "inverted":
            return ("white lines on black", ".png", ("bytes", _encode_image(255 - img)), False)
        if variant == "jpeg":
            return ("the sketch as JPEG", ".jpg", ("bytes", _encode_image(img, ".jpg")), None)
        return ("the sketch as BMP", ".bmp", ("bytes", _encode_image(img, ".bmp")), False)
    if kind == "specks":
        k = draw(st.integers(1, 60))
        img = np.full((224, 224), 255, np.uint8)
        rng = np.random.default_rng(k)
        img[rng.integers(0, 224, k), rng.integers(0, 224, k)] = 0
        return (f"{k} isolated dark pixels on white", ".png", ("bytes", _encode_image(img)), True)
    if kind == "noise":
        p = draw(st.sampled_from((0.5, 0.1, 0.9)))
        img = np.where(np.random.default_rng(1).random((224, 224)) < p, 0, 255).astype(np.uint8)
        return (f"random noise, {p:.0%} dark", ".png", ("bytes", _encode_image(img)), None)
    if kind == "svg garbage":
        text = draw(st.text(max_size=200))
        variant = draw(
            st.sampled_from(
                (
                    text,
                    "<svg",
                    '<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L nan inf"/></svg>',
                    '<svg xmlns="http://www.w3.org/2000/svg" width="-5" height="0"/>',
                    '<?xml version="1.0"?><!DOCTYPE s [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>'
                    "<svg>&b;</svg>",
                )
            )
        )
        return (f"SVG text {short(variant, 60)}", ".svg", ("bytes", variant.encode("utf-8", "surrogatepass")), True)
    if kind == "svg":
        variant = draw(st.sampled_from(("blank", "huge", "png inside", "valid")))
        if variant == "blank":
            svg = b'<svg xmlns="http://www.w3.org/2000/svg" width="224" height="224"></svg>'
            return ("a blank SVG", ".svg", ("bytes", svg), True)
        if variant == "huge":
            svg = (
                b'<svg xmlns="http://www.w3.org/2000/svg" width="1e9" height="1e9">'
                b'<line x1="0" y1="0" x2="1e9" y2="1e9" stroke="black"/></svg>'
            )
            return ("an SVG 1e9 px wide", ".svg", ("bytes", svg), None)
        if variant == "png inside":
            return ("PNG bytes named .svg", ".svg", ("bytes", png), True)
        return ("the sample's SVG", ".svg", ("copy", f"{SAMPLE}/sketches/goal_01.svg"), False)
    if kind == "other suffix":
        suffix = draw(st.sampled_from((".gif", ".tif", ".PNG", ".webp", "")))
        return (f"the sketch PNG named {suffix or '(no suffix)'}", suffix, ("bytes", png), suffix != ".PNG")
    variant = draw(st.sampled_from(("missing", "dir")))
    if variant == "dir":
        return ("the sketch path is a folder", ".png", ("dir",), True)
    return ("the sketch file does not exist", ".png", None, True)


@st.composite
def sketch_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """A step's sketch, or the --overlay drawing, replaced by a bad one; or the sketch and the
    camera's image_size changed together (odd sizes and aspect ratios that pass the size check)."""
    doc, files = base_problem(), sample_files()
    if draw(st.integers(0, 5)) == 0:
        import cv2

        sizes = ((8, 8), (8, 4096), (4096, 8), (9, 13), (31, 17), (64, 64), (1000, 10)) + (((4096, 4096),) if slow else ())
        w, h = draw(st.sampled_from(sizes))  # 4096 x 4096 px takes 15 s to draw
        interp = draw(st.sampled_from(("nearest", "area")))
        img = cv2.resize(_sketch_image(), (w, h), interpolation=cv2.INTER_NEAREST if interp == "nearest" else cv2.INTER_AREA)
        doc["camera"]["image_size"] = [w, h]
        files["sketches/s.png"] = ("bytes", _encode_image(img))
        files["problems/p.json"] = ("bytes", encode(doc))
        argv = solve_argv() if slow and w * h <= 10**5 and draw(st.integers(0, 7)) == 0 else render_argv()
        return make_case("sketch", f"sketch and camera image_size both {w}x{h} ({interp} resize)", argv, files, None)
    label, suffix, spec, expect = draw(sketch_files())
    if draw(st.integers(0, 3)) == 0:
        if spec is not None:
            files[f"sketches/bad{suffix}"] = spec
        argv = (*render_argv(), "--overlay", f"{{d}}/sketches/bad{suffix}")
        return make_case("sketch", f"--overlay: {label}", argv, files, expect)
    return sketch_case(label, suffix, spec, expect, solve=slow and draw(st.integers(0, 24)) == 0)


def sketch_case(label: str, suffix: str, spec: FileSpec | None, expect: bool | None, solve: bool = False) -> Case:
    """The sample problem with its step's sketch replaced by `spec` (None: no file)."""
    doc, files = base_problem(), sample_files()
    doc["steps"][0]["sketch"] = f"../sketches/bad{suffix}"
    if spec is not None:
        files[f"sketches/bad{suffix}"] = spec
    files["problems/p.json"] = ("bytes", encode(doc))
    return make_case("sketch", f"step sketch: {label}", solve_argv() if solve else render_argv(), files, expect)
