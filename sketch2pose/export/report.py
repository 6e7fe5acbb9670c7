"""`report.html`: one self-contained page per solve, to check it by eye.

Per step: the sketch as the solver read it, the solved pose's drawing, their overlay, the
status and the evidence behind it (how much of the sketch the drawing leaves unexplained, the
depth rule, the rules that ran, the ladder's rungs, the flags); above them a 3-D view of the
assembly (the GLB, embedded) with a slider that builds it step by step; and, where the arm ran,
its video and the insertion forces. Images and the GLB are inlined as data; the viewer
(`viewer.js`, written for this project) is inlined too: the page asks the network for nothing.
The arm's videos stay files beside the page (inlined they would make it tens of MB).
"""

from __future__ import annotations

import base64
import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class ArmSection:
    """What the arm did, for the report (paths relative to the report's folder).

    Attributes:
        rows: one dict per part: part, status, reason.
        video: the arm's video; close_up: the insertions' close-up video; forces: a PNG plot.
        summary: one line of figures.
    """

    rows: list[dict] = field(default_factory=list)
    video: str | None = None
    close_up: str | None = None
    forces: Path | None = None
    summary: str = ""


def _png_uri(image: np.ndarray) -> str:
    bgr = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    ok, data = cv2.imencode(".png", bgr, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return "data:image/png;base64," + base64.b64encode(data.tobytes()).decode() if ok else ""


def _figure(image: np.ndarray | None, caption: str) -> str:
    if image is None:
        return ""
    return f'<figure><img alt="{caption}" src="{_png_uri(image)}"><figcaption>{caption}</figcaption></figure>'


def _badge(status: str) -> str:
    return f'<span class="badge {html.escape(status)}">{html.escape(status)}</span>'


def _fmt(x, digits: int = 3) -> str:
    if isinstance(x, float):
        return "n/a" if not np.isfinite(x) else f"{x:.{digits}g}"
    return html.escape(str(x))


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _table(rows: list[tuple[str, str]]) -> str:
    return "<table>" + "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows if v not in ("", None)) + "</table>"


def step_card(step: dict, images: dict | None) -> str:
    """The HTML of one step of result.json; `images`: its "sketch", "drawing" and "overlay"
    (uint8 arrays, grey or RGB), those there are."""
    ev = step.get("evidence") or {}
    flags = []
    if step.get("undetermined"):
        flags.append("undetermined: " + step["undetermined"])
    if ev.get("why"):
        flags.append(ev["why"])
    if step.get("error"):
        flags.append("error: " + step["error"])
    evidence = []
    if ev:
        floor = ev.get("floor") or {}
        nan = float("nan")
        evidence = [
            ("sketch lines unexplained", f"{_pct(ev.get('unexplained', nan))} (floor {_pct(ev.get('unexplained_floor', 0))})"),
            (
                "drawn lines missing",
                f"{_pct(ev.get('missing', nan))} (placed parts' own: {_pct(floor.get('placed_missing', 0))})",
            ),
            ("mean line offset", f"{_fmt(ev.get('mean_px', nan))} px (tolerance {_fmt(floor.get('tolerance_px', nan))} px)"),
            ("regions to check", str(len(ev["regions"])) if ev.get("regions") else ""),
        ]
    rungs = ", ".join(f"{r['rung']} ({r['drawings']} drawings, {'explained' if r.get('explained') else 'not explained'})"
                      for r in step.get("rungs") or [])  # fmt: skip
    rules = "".join(
        f"<li>{html.escape(d['rule'])}: {'moved' if d['changed'] else 'kept'}, {d['kind']}"
        + (f", over {html.escape(d['overrode'])}" if d.get("overrode") else "") + "</li>"
        for d in step.get("decisions") or []
    )  # fmt: skip
    rows = [
        ("distance", f"{_fmt(step.get('distance_px', float('nan')))} px"),
        ("drawings rendered", str(step.get("renders", ""))),
        ("agent steps", str(step.get("agent_steps", 0)) if step.get("agent_steps") else ""),
        ("time", f"{step.get('seconds', 0):.1f} s"),
        *evidence,
        ("depth rule", html.escape(step.get("depth_rule", ""))),
        ("rungs", html.escape(rungs)),
        ("flags", "<br>".join(html.escape(f) for f in flags)),
    ]
    imgs = images or {}
    pictures = (_figure(imgs.get("sketch"), "the sketch, as read") + _figure(imgs.get("drawing"), "the solved pose, drawn")
                + _figure(imgs.get("overlay"), "overlay: sketch blue, solved red, both black"))  # fmt: skip
    status = step.get("status", "failed")
    ran = len(step.get("decisions") or [])
    details = f"<details><summary>the rules that ran ({ran})</summary><ul>{rules}</ul></details>" if rules else ""
    group = step.get("group")
    of = f" (the file's step {group})" if group is not None and group != step["index"] else ""
    if step.get("subassembly"):
        of = f" of subassembly <b>{html.escape(step['subassembly'])}</b>{of}"
    head = f"<b>step {step['index']}</b>{of}: adds <b>{html.escape(step['part'])}</b> {_badge(status)}"
    body = f'<div class="images">{pictures}</div>{_table(rows)}{details}'
    anchor = f"step-{html.escape(step.get('subassembly') or '')}{step['index']}"
    return f'<div class="step is-{html.escape(status)}" id="{anchor}">{head}{body}</div>'


def _arm_row(r: dict) -> str:
    done = r["status"] in ("assembled", "fixtured")
    why = html.escape(r.get("reason") or "")
    status = f"{_badge('ok' if done else 'failed')} {html.escape(r['status'])}"
    return f"<tr><td>{html.escape(r['part'])}</td><td>{status}</td><td>{why}</td></tr>"


def arm_html(arm: ArmSection | None, folder: Path) -> str:
    if arm is None:
        return ""
    rows = "".join(_arm_row(r) for r in arm.rows)
    head = "<tr><th>part</th><th>status</th><th>why</th></tr>"
    parts = [f"<h2>The arm (MuJoCo physics)</h2><p>{html.escape(arm.summary)}</p><table>{head}{rows}</table>"]
    for label, name in (("the arm", arm.video), ("close-up of the insertions", arm.close_up)):
        if name and (folder / name).is_file():
            src = html.escape(name)
            parts.append(f'<p>{label}: <code>{src}</code><br><video controls muted preload="metadata" src="{src}"></video></p>')
    if arm.forces is not None and arm.forces.is_file():
        uri = _png_uri(cv2.cvtColor(cv2.imread(str(arm.forces)), cv2.COLOR_BGR2RGB))
        parts.append(f'<p>wrist forces during the insertions<br><img class="forces" alt="insertion forces" src="{uri}"></p>')
    return "".join(parts)


def _legend_row(node: dict, material: dict) -> str:
    rgb = ",".join(str(int(255 * c)) for c in material["pbrMetallicRoughness"]["baseColorFactor"][:3])
    step = node["extras"]["step"]
    when = "given" if step < 0 else f"step {step}"
    swatch = f'<span class="swatch" style="background: rgb({rgb})"></span>'
    return f'<div>{swatch}{html.escape(node["name"])} <span class="muted">{when}</span></div>'


def report_html(result: dict, images: list[dict], glb: bytes, title: str, subtitle: str = "",
                arm: ArmSection | None = None, folder: Path | None = None) -> str:  # fmt: skip
    """The page for `result` (result.json's mapping); `images[k]` are step k's pictures."""
    steps = result.get("steps") or []
    counts = {s: sum(1 for x in steps if x.get("status") == s) for s in ("ok", "doubtful", "failed")}
    seconds = sum(float(x.get("seconds", 0)) for x in steps)
    summary = (
        " ".join(f"<span>{_badge(s)} {n}</span>" for s, n in counts.items() if n)
        + f"<span>{len(steps)} steps, {seconds:.1f} s solving</span>"
    )
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in result.get("notes") or [])
    gltf = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])
    legend = "".join(_legend_row(n, m) for n, m in zip(gltf["nodes"][1:], gltf["materials"]))
    names = {-1: "the parts given"} | {int(s["index"]): f"step {s['index']}: adds {s['part']}" for s in steps}
    cards = "".join(step_card(s, images[k] if k < len(images) else None) for k, s in enumerate(steps))
    fill = {
        "title": html.escape(title),
        "subtitle": html.escape(subtitle),
        "summary": summary,
        "notes": f"<ul>{notes}</ul>" if notes else "",
        "legend": legend,
        "arm": arm_html(arm, folder or Path(".")),
        "steps": cards,
        "viewer_js": (HERE / "viewer.js").read_text(),
        "glb_base64": base64.b64encode(glb).decode(),
        "step_names": json.dumps(names),
    }
    page = (HERE / "report.html").read_text()
    for key, value in fill.items():
        page = page.replace("{{" + key + "}}", value)
    return page


def write_report(out: str | Path, *args, **kwargs) -> Path:
    """Write `report_html(*args, **kwargs)` to `out` (whole or not at all); returns `out`."""
    out = Path(out)
    kwargs.setdefault("folder", out.parent)
    tmp = out.with_name(out.name + ".part")
    tmp.write_text(report_html(*args, **kwargs), encoding="utf-8")
    os.replace(tmp, out)
    return out
