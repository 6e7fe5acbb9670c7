import numpy as np
import trimesh

from sketch2pose.cad.edges import FINE_FEATURE_EDGES, chain_edges, extract_edges, simplify_chains


def reference_chains(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The walk `chain_edges` does in arrays, written as the plain loop it replaced."""
    adjacency: dict[int, list[int]] = {}
    for i, (a, b) in enumerate(edges):
        adjacency.setdefault(int(a), []).append(i)
        adjacency.setdefault(int(b), []).append(i)
    used = np.zeros(len(edges), bool)
    out, start = [], []
    for seed in [v for v, es in adjacency.items() if len(es) != 2] + list(adjacency):
        for first in adjacency[seed]:
            if used[first]:
                continue
            v, e, new = seed, first, True
            while e is not None and not used[e]:
                used[e] = True
                a, b = (int(x) for x in edges[e])
                w = b if a == v else a
                out.append((v, w))
                start.append(new)
                new, v = False, w
                e = next((x for x in adjacency[v] if not used[x]), None) if len(adjacency[v]) == 2 else None
    return np.asarray(out, np.int64).reshape(-1, 2), np.asarray(start, bool)


def test_chains_match_the_walk_on_random_graphs():
    rng = np.random.default_rng(0)
    for _ in range(300):
        n = int(rng.integers(2, 40))
        e = rng.integers(0, n, size=(int(rng.integers(1, 60)), 2))
        e = np.unique(np.sort(e[e[:, 0] != e[:, 1]], axis=1), axis=0)
        if not len(e):
            continue
        rng.shuffle(e)
        e = np.where(rng.random((len(e), 1)) < 0.5, e, e[:, ::-1])  # either direction
        got, want = chain_edges(e), reference_chains(e)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_chains_of_a_mesh_a_loop_of_two_and_nothing():
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    ang = np.degrees(box.face_adjacency_angles)
    f = box.face_adjacency_edges[ang > 30]
    got, want = chain_edges(f), reference_chains(f)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    two = np.array([[0, 1], [1, 0]])  # two edges between the same vertices: one closed chain
    edges, start = chain_edges(two)
    assert edges.tolist() == [[0, 1], [1, 0]] and start.tolist() == [True, False]
    edges, start = chain_edges(np.zeros((0, 2), np.int64))
    assert edges.shape == (0, 2) and start.shape == (0,)


def test_simplified_chains_stay_within_the_tolerance():
    n = 5000
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    v = np.stack([np.cos(a), np.sin(a), np.zeros(n)], axis=1)  # a circle of radius 1 in 5000 edges
    v = np.vstack([v, [[2.0, 0, 0], [3.0, 0, 0], [4.0, 0, 0]]])  # and a straight chain in 2 edges
    ring = np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)
    edges, start = chain_edges(np.vstack([ring, [[n, n + 1], [n + 1, n + 2]]]))
    out, out_start = simplify_chains(v, edges, start, 1e-4)
    assert out_start.sum() == start.sum() == 2
    assert 100 < len(out) < 300  # sagitta 1e-4 of a unit circle: about 220 chords
    assert [n, n + 2] in out.tolist()  # the straight chain is one edge
    inside = ~out_start[1:]
    assert (out[:-1, 1][inside] == out[1:, 0][inside]).all()  # still chained
    # every dropped circle point lies within the tolerance of its chord
    kept = out[out[:, 0] < n]
    angles = np.sort(a[np.unique(kept)])
    gaps = np.diff(np.r_[angles, angles[0] + 2 * np.pi])
    assert (1 - np.cos(gaps.max() / 2)) <= 1e-4 + 1e-12


def test_coarse_meshes_keep_every_edge_fine_ones_are_thinned():
    coarse = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=64)
    e = extract_edges(coarse)
    assert len(e.feature) == 128  # two rims of 64 edges, as tessellated
    fine = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=FINE_FEATURE_EDGES)
    f = extract_edges(fine)
    assert f.feature_chain_start.sum() == 2 and len(f.feature) < 1000
