"""`sketch2pose demo`: the whole pipeline on a bundled multi-part assembly.

1. Draw the assembly's manual (one ISO line drawing per step) and write it as a problem file.
2. Solve it from the drawings with the shipped agent (Algorithm 1): poses, overlays.
3. Compare with the true poses (the demo knows them; the solver never reads them).
4. The arm assembles the parts at the solved poses in MuJoCo physics; a video is written.
5. A summary table (summary.md) with the figures of every step; the assembly as CAD
   (assembly.step, assembly.glb) and report.html, to look at it all in a browser.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.export import ArmSection, write_exports
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve, write_result


def run_demo(assembly: str = "table", out: str | Path = "out/demo", video: bool = True, method: str = "refine") -> dict:
    out = Path(out)
    t0 = time.perf_counter()
    asm = load_assembly(assembly)
    print(f"[1/4] drawing the manual of '{asm.name}' ({len(asm.parts)} parts) into {out}/manual")
    paths = write_manual(asm, out / "manual")
    problem = load_problem(paths["problem"])
    print(f"[2/4] solving {len(problem.steps)} steps from the drawings ({method})")
    result = solve(problem, SolverConfig(method=method))
    images: list[dict] = []
    write_result(result, problem, out / "result.json", images=images)
    truth = load_poses(paths["truth"])
    cam = problem.camera
    rows = []
    for s in result.steps:
        row = {"step": s.index, "part": s.part, "status": s.status, "agent_steps": s.agent_steps, "renders": s.renders}
        row["undetermined"] = s.undetermined
        row.update({"distance_px": s.distance_px, "seconds": s.seconds, "depth_rule": s.depth_rule})
        if s.pose is not None:
            part = problem.part(s.part)
            e = pose_errors(
                s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh,
                view_dir=np.asarray(cam.view_dir), screen_right=np.asarray(cam.screen_right),
                screen_up=np.asarray(cam.screen_up), units_per_px=cam.units_per_px,
            )  # fmt: skip
            row.update({"rotation_deg": e.rotation_deg, "plane": e.translation_in_plane, "along_view": e.translation_along_view})
            row.update({"mspd_px": e.mspd_px, "adds": e.adds, "adds_ok": e.within()})
        rows.append(row)
    t_solve = time.perf_counter() - t0
    report = None
    if video:
        from robot_sim import assemble

        print("[3/4] the arm assembles the parts at the solved poses (MuJoCo physics)")
        from sketch2pose.geometry.symmetry import nearest_equivalent_pose

        # A symmetric part's solved pose is one of many that look the same: hand the arm the one
        # nearest its mesh frame, so it does not turn a leg about its own axis for nothing.
        poses = {**problem.known, **result.poses}
        placed = [p for p in asm.parts if p.name in poses]
        poses = {p.name: nearest_equivalent_pose(poses[p.name], p.symmetry) for p in placed}
        fastened = [n for n in asm.fastened if n in poses]
        report = assemble(placed, poses, fastened=fastened, video_path=out / "assembly.mp4", progress=True)
        arm = {r.name: r for r in report.parts}
        for row in rows:
            r = arm.get(row["part"])
            if r is not None:
                row["arm_status"] = r.status  # assembled / fixtured / infeasible / failed / not attempted
                row["arm_reason"] = r.failure_reason
                row["arm_error_mm"] = r.error_pos_units
                row["arm_error_deg"] = r.error_rot_deg
                row["arm_contacts"] = len(r.contacts)
                if r.insertion is not None:
                    row["insert_peak_n"] = r.insertion.peak_force
                    row["insert_seconds"] = r.insertion.duration if r.insertion.seated else None
                if r.T_assembly_part is not None and row["part"] in truth:
                    # Where the arm left the part, against the truth: the solve's error plus the arm's.
                    part = problem.part(row["part"])
                    e = pose_errors(
                        r.T_assembly_part, truth[row["part"]], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh
                    )
                    row["placed_vs_truth_mm"] = e.translation
                    row["placed_vs_truth_deg"] = e.rotation_deg
    print("[4/4] summary, the assembly as CAD, the report")
    md = _summary_md(asm.name, rows, result.notes, time.perf_counter() - t0, t_solve, report)
    arm_section = None
    if report is not None:
        arm_rows = [{"part": p.name, "status": p.status, "reason": p.failure_reason} for p in report.parts]
        arm_section = ArmSection(
            arm_rows, "assembly.mp4", "assembly_insertion.mp4", out / "assembly_forces.png", _arm_line(report)
        )
    written = write_exports(problem, result, out / "result.json", images, arm=arm_section, title=asm.name)
    (out / "summary.md").write_text(md)
    (out / "summary.json").write_text(
        json.dumps({"assembly": asm.name, "steps": rows, "seconds": time.perf_counter() - t0}, indent=1, default=float)
    )
    print(md)
    print("wrote " + ", ".join(str(p) for p in written.values()) + f" (open {written['report']} in a browser)")
    return {"rows": rows, "out": out, "written": written}


def _arm_line(report) -> str:
    contacts = sum(len(p.contacts) for p in report.parts)
    return (
        f"{report.success_rate:.0%} of the parts assembled at their solved poses; "
        f"arm contacts with the table or placed parts: {contacts}; real-time factor "
        f"{report.sim_time / max(report.wall_time, 1e-9):.1f}; welds on at the end: {list(report.active_welds) or 'none'}."
    )


def _summary_md(name: str, rows: list[dict], notes: list[str], seconds: float, t_solve: float, report) -> str:
    units = "mm"
    lines = [
        f"# sketch2pose demo: {name}",
        "",
        f"Solved from the drawings in {t_solve:.1f} s; whole demo {seconds:.1f} s.",
        "",
        f"| step | part | status | agent steps | renders | drawing dist [px] | rot err [deg] | plane err [{units}] "
        f"| depth err [{units}] | ADD-S ok | depth rule | arm: status, rest vs solved [mm / deg] | placed vs truth [mm / deg] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        arm = f"{r['arm_status']}: {r['arm_error_mm']:.2f} / {r['arm_error_deg']:.2f}" if "arm_status" in r else "-"
        placed = f"{r['placed_vs_truth_mm']:.2f} / {r['placed_vs_truth_deg']:.2f}" if "placed_vs_truth_mm" in r else "-"
        if "rotation_deg" in r:
            ok = "yes" if r["adds_ok"] else "no"
            lines.append(
                f"| {r['step']} | {r['part']} | {r['status']}{' (undetermined)' if r.get('undetermined') else ''} "
                f"| {r['agent_steps']} | {r['renders']} | {r['distance_px']:.2f} "
                f"| {r['rotation_deg']:.2f} | {r['plane']:.2f} | {r['along_view']:.2f} | {ok} | {r['depth_rule']} "
                f"| {arm} | {placed} |"
            )
        else:
            lines.append(f"| {r['step']} | {r['part']} | {r['status']} | | | | | | | | | | |")
    lines.append("")
    if report is not None:
        lines.append(
            f"Arm (MuJoCo physics: friction grasp, force-controlled insertion, judged 1 s after release): "
            f"video {report.video_path}, close-up of the insertions {report.close_up_path}, wrist forces "
            f"{Path(report.video_path).with_name('assembly_forces.png')}; {_arm_line(report)}"
        )
        for p in report.parts:
            if p.status not in ("assembled", "fixtured"):
                lines.append(f"- {p.name}: {p.status}: {p.failure_reason}")
    lines.extend(notes)
    return "\n".join(lines) + "\n"
