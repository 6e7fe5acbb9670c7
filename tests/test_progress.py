"""-q, -v and --json: the same switches on every command; the event log's schema."""

import argparse
import json
import sys

from sketch2pose import progress
from sketch2pose.cli import main
from tests.datasets import FREECAD

PROBLEM = FREECAD / "problems" / "goal_00.json"


def _events(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines()]


def test_json_gives_only_events_on_stdout_from_start_to_end(tmp_path, capsys):
    stdout = sys.stdout
    assert main(["solve", str(PROBLEM), "--out", str(tmp_path / "result.json"), "--json"]) == 0
    assert sys.stdout is stdout  # put back when the command returns
    events = _events(capsys.readouterr().out)
    assert all(e["schema"] == progress.SCHEMA and e["command"] == "sketch2pose solve" for e in events)
    assert events[0]["event"] == "start" and events[-1] == {**events[-1], "event": "end", "exit_status": 0}
    bars = [e for e in events if e["event"] == "progress"]
    assert bars and bars[-1]["done"] == bars[-1]["total"] == 1 and bars[-1]["task"] == "solve" and "peg" in bars[-1]["now"]
    texts = [e["text"] for e in events if e["event"] == "message"]
    assert any(t.startswith("step 0 peg: ok") for t in texts) and any("report.html" in t for t in texts)
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)


def test_quiet_prints_nothing_and_the_switches_go_before_or_after_the_command(tmp_path, capsys):
    assert main(["-q", "solve", str(PROBLEM), "--out", str(tmp_path / "a" / "result.json")]) == 0
    assert capsys.readouterr().out == ""
    assert main(["list", "-q"]) == 0 and capsys.readouterr().out == ""
    assert main(["list", "-v"]) == 0 and "table" in capsys.readouterr().out
    assert (tmp_path / "a" / "report.html").is_file()  # quiet, not idle


def test_an_error_is_one_line_on_stderr_and_an_event(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "none.json"), "--out", str(tmp_path / "r.json"), "--json"]) == 2
    captured = capsys.readouterr()
    events = _events(captured.out)
    assert [e["event"] for e in events] == ["start", "error", "end"] and events[1]["exit_status"] == 2
    assert captured.err.count("\n") == 1 and captured.err.startswith("sketch2pose: error:")


def test_a_bar_sends_at_most_one_event_a_second_and_one_when_it_closes(capsys):
    progress.start("test", argparse.Namespace(json_events=True), [])
    try:
        bar = progress.Bar(total=1000, desc="work", unit="item")
        for _ in range(1000):
            bar.update(1)
        bar.close()
        bar.close()
    finally:
        progress.finish(0)
    events = [e for e in _events(capsys.readouterr().out) if e["event"] == "progress"]
    assert 1 <= len(events) <= 3 and events[-1]["done"] == 1000 and events[-1]["eta_s"] == 0.0


def test_the_arm_takes_the_same_switches(capsys):
    from robot_sim.__main__ import main as robot_main

    assert robot_main(["nope", "--json"]) == 2
    events = _events(capsys.readouterr().out)
    assert [e["event"] for e in events] == ["start", "error", "end"] and events[0]["command"] == "robot_sim"
