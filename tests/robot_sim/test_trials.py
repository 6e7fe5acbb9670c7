"""Trial targets: seeded, of the asked size, offsets in the table plane; the summary's arithmetic."""

import numpy as np
import pytest

from robot_sim.errors import RobotError
from robot_sim.layout import choose_assembly_frame
from robot_sim.trials import TrialSettings, disturbed_targets, summarise
from sketch2pose.cad.library import load_assembly


@pytest.fixture(scope="module")
def table():
    return load_assembly("table")


def test_noise_is_seeded_and_of_the_asked_size(table):
    s = TrialSettings(200, 0.3, 0.5, seed=3)
    d = []
    for k in range(200):
        t, _ = disturbed_targets(table, s, k)
        d.append(t["leg1"][:3, 3] - table.assembled["leg1"][:3, 3])
    rms = float(np.sqrt(np.mean(np.sum(np.square(d), axis=1))))
    assert rms == pytest.approx(0.3, rel=0.15)  # mm
    a, _ = disturbed_targets(table, s, 7)
    b, _ = disturbed_targets(table, s, 7)
    np.testing.assert_array_equal(a["leg2"], b["leg2"])
    np.testing.assert_array_equal(a["top"], table.assembled["top"])  # the base is not moved


def test_an_offset_moves_every_target_in_the_table_plane(table):
    s = TrialSettings(1, offset_mm=3.0)
    t, noise = disturbed_targets(table, s, 0)
    assert noise == (0.0, 0.0)
    parts = list(table.parts)
    metric = []
    for p in parts:
        T = table.assembled[p.name].copy()
        T[:3, 3] *= 1e-3
        metric.append(T)
    meshes = [p.mesh.copy().apply_scale(1e-3) for p in parts]
    R_wa = choose_assembly_frame(meshes, metric).T_world_assembly[:3, :3]
    for p in parts[1:]:
        shift = R_wa @ (t[p.name][:3, 3] - table.assembled[p.name][:3, 3])
        assert np.linalg.norm(shift) == pytest.approx(3.0) and abs(shift[2]) < 1e-9


def test_a_part_not_attempted_counts_as_not_assembled():
    rows = [
        {"parts": [{"name": "b", "status": "fixtured", "assembled": False, "reason": None, "peak_force_n": None,
                    "time_to_seat_s": None},
                   {"name": "p", "status": "assembled", "assembled": True, "reason": None, "peak_force_n": 7.0,
                    "time_to_seat_s": 2.0},
                   {"name": "q", "status": "infeasible", "assembled": False, "reason": "jammed 3.1 mm above", "peak_force_n": 9.0,
                    "time_to_seat_s": None},
                   {"name": "r", "status": "not attempted", "assembled": False, "reason": "grasp", "peak_force_n": None,
                    "time_to_seat_s": None}],
         "active_welds": [], "sim_s": 10.0, "wall_s": 5.0},
    ]  # fmt: skip
    s = summarise("x", TrialSettings(1), rows)
    assert s["success_rate"] == pytest.approx(1 / 3) and s["attempted"] == 2 and s["parts_total"] == 3
    assert s["parts"]["q"]["reasons"] == {"jammed": 1} and s["parts"]["r"]["reasons"] == {"not attempted: grasp": 1}
    assert s["real_time_factor"] == 2.0 and s["time_to_seat_s_median"] == 2.0
    with pytest.raises(RobotError, match="noise"):
        TrialSettings(1, noise_mm=-1.0)


def test_the_command_line_rejects_bad_input_in_one_line(capsys):
    from robot_sim.__main__ import main

    bad = (["nope"], ["table", "--trials", "0"], ["table", "--trials", "2", "--noise", "x"], ["table", "--offset", "3"])
    for argv in bad:
        with pytest.raises(SystemExit) as e:
            raise SystemExit(main(argv))
        assert e.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("robot_sim: error:")
