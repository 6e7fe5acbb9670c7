"""Identical parts added by one step are interchangeable: which instance went where.

A step that adds four legs of one mesh names them leg1 to leg4, but its drawing cannot say
which leg is which: the solver places each where the drawing has a leg, and any of them may
land on the truth's leg3. Scoring against a truth therefore matches each group of identical
parts to the truth's poses of that group by the assignment of least total ADD-S (Hungarian).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from sketch2pose.geometry.poses import pose_errors


def identical(a, b) -> bool:
    """Whether two parts are the same solid: one file's one solid, or meshes of the same
    vertices (to 1e-6 of their size, in any order)."""
    if a.source is not None and a.source == b.source and a.solid == b.solid:
        return True
    va, vb = np.asarray(a.mesh.vertices), np.asarray(b.mesh.vertices)
    if va.shape != vb.shape or len(a.mesh.faces) != len(b.mesh.faces):
        return False
    tol = 1e-6 * max(float(np.ptp(va, axis=0).max()), 1e-12)
    return bool(np.allclose(np.sort(va, axis=0), np.sort(vb, axis=0), atol=tol))


def interchangeable(problem) -> list[tuple[str, ...]]:
    """Groups (of two or more) of identical parts that one file step adds together."""
    out: list[tuple[str, ...]] = []
    seen: set[str] = set()
    for step in problem.steps:
        for name in step.together:
            if name in seen:
                continue
            same = [n for n in step.together if n not in seen and identical(problem.part(name), problem.part(n))]
            seen.update(same)
            if len(same) > 1:
                out.append(tuple(same))
    return out


def match_truth(problem, found: dict[str, np.ndarray], truth: dict[str, np.ndarray]) -> dict[str, str]:
    """found part -> the truth part it is scored against: itself, or, within a group of
    interchangeable parts, the instance of the least-total-ADD-S assignment."""
    match = {n: n for n in found}
    for group in interchangeable(problem):
        names = [n for n in group if n in found and n in truth]
        if len(names) < 2:
            continue
        mesh = problem.part(names[0]).mesh
        cost = np.array([[pose_errors(found[a], truth[b], mesh.vertices, surface=mesh).adds for b in names] for a in names])
        rows, cols = linear_sum_assignment(cost)
        match.update({names[i]: names[j] for i, j in zip(rows, cols)})
    return match
