"""The fuzz runner's verdicts (tests/fuzz/case.py `classify`), on stderr shapes written out by hand:
a fuzz run that counts a broken message as clean would pass while the CLI's promise is broken.

Exit status 2 is clean only with main's one line `sketch2pose: error: ...` as the whole of stderr,
or argparse's usage followed by one `sketch2pose [command]: error: ...` line; an exception escaping
main is a traceback that names the innermost package frame. Under 2 s: two cheap CLI runs, the rest on
strings.
"""

from __future__ import annotations

import pytest

from tests.fuzz.case import classify, run_case

USAGE = "usage: sketch2pose render [-h] [--poses POSES] --out OUT\n                          target\n"


@pytest.mark.parametrize(
    "stderr",
    [
        "sketch2pose: error: no such file '{d}/p.json'\n",
        USAGE + "sketch2pose render: error: the following arguments are required: --out\n",
        "usage: sketch2pose [-h] [-v] {render,solve} ...\nsketch2pose: error: the following arguments are required: command\n",
    ],
)
def test_clean_errors(stderr: str) -> None:
    out = classify(2, stderr, None, 0.1)
    assert out.kind == "clean", out.report()
    assert out.message == stderr.splitlines()[-1]


@pytest.mark.parametrize(
    ("stderr", "label"),
    [
        ("sketch2pose: error: while parsing a flow sequence\n  in '{d}/c.yaml', line 1\n", "NotOneLine"),
        ("WARNING something happened\nsketch2pose: error: bad\n", "NotOneLine"),
        ("sketch2pose: error: bad\n\n", "NotOneLine"),
        ("sketch2pose: error: bad\nsketch2pose: error: again\n", "NotOneLine"),
        (USAGE + "sketch2pose render: error: one\nsketch2pose render: error: two\n", "NotOneLine"),
        ("not a usage line\nsketch2pose render: error: x\n", "NotOneLine"),
        ("sketch2pose render: error: x\n", "NotOneLine"),  # argparse's line without the usage before it
        ("error: bad\n", "NoErrorLine"),
        ("", "NoErrorLine"),
    ],
)
def test_broken_messages(stderr: str, label: str) -> None:
    out = classify(2, stderr, None, 0.1)
    assert (out.kind, out.exc_type) == ("traceback", label), out.report()


def test_printed_traceback_and_bad_status() -> None:
    printed = "Traceback (most recent call last):\n  File 'x.py', line 1\nValueError: x\n"
    assert classify(2, printed, None, 0.1).exc_type == "PrintedTraceback"
    assert classify(3, "", None, 0.1).exc_type == "BadExitStatus"
    assert classify(1, "anything\non lines\n", None, 0.1).kind == "ok"


def test_escaping_exception_names_the_package_frame(tmp_path, monkeypatch) -> None:
    import sketch2pose.cli as cli

    def broken(args: object) -> int:
        raise ValueError("not a Sketch2PoseError")

    monkeypatch.setattr(cli, "cmd_list", broken)  # main builds its parser per call: `list` now runs this
    out = run_case(["list"], tmp_path)
    assert (out.kind, out.exc_type, out.rc) == ("traceback", "ValueError", None), out.report()
    assert out.frame is not None and out.frame.startswith("sketch2pose/cli.py:") and out.frame.endswith("(main)")
    assert out.where is not None and out.where.endswith("(broken)")


def test_real_usage_error(tmp_path) -> None:
    out = run_case(["render"], tmp_path)
    assert (out.kind, out.rc) == ("clean", 2), out.report()
    assert out.message.startswith("sketch2pose render: error: ")
