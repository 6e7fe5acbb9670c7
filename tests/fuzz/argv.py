"""The argv family: command lines with one bad item (a missing or extra argument, a bad number, a
path that is a folder, a file of the wrong kind or the output itself), each on a command that
rejects it or finishes in about a second, and a few random tokens after `render`, `list` or an
unknown subcommand.

`solve` appears only with something refused before solving. The long profile now and then draws
from SLOW_ARGV_VARIANTS too: more bad `solve` outputs and truths, and a 4096 px render.
"""

from __future__ import annotations

from hypothesis import strategies as st

from tests.fuzz.case import Case, make_case
from tests.fuzz.configs import BASE_CONFIG
from tests.fuzz.documents import encode
from tests.fuzz.inputs import render_argv, sample_files, solve_argv


def _argv_variants() -> list[tuple[str, tuple[str, ...], bool | None]]:
    """(label, argv, expect_error): one bad item each, on commands that reject it (or finish) in
    about a second; `solve` only with something refused before solving."""
    P, T, OUT, SKETCH = "{d}/problems/p.json", "{d}/problems/truth.json", "{d}/out", "{d}/sketches/s.png"
    render = ("render", P, "--poses", T, "--out", OUT)
    table = ("render", "table", "--out", OUT)
    ev = ("evaluate", "--only", "freecad", "--freecad", "{d}/no_freecad", "--episodes", "1", "--out", OUT)
    solve = ("solve", P, "--out", "{d}/out/r.json")
    cfg = ("train", "{d}/c.yaml", "--run", "{d}/run", "--timesteps", "0")
    v: list[tuple[str, tuple[str, ...], bool | None]] = [
        ("no arguments", (), True),
        ("--bogus", ("--bogus",), True),
        ("unknown subcommand", ("bogus",), True),
        ("subcommand in capitals", ("RENDER", P, "--out", OUT), True),
        ("-v alone", ("-v",), True),
        ("--help", ("--help",), False),
        ("render --help", ("render", "--help"), False),
        ("--version", ("--version",), True),
        ("-v list", ("-v", "list"), False),
        ("list extra", ("list", "extra"), True),
        ("list --bogus", ("list", "--bogus"), True),
        ("render with nothing", ("render",), True),
        ("render without --out", ("render", P), True),
        ("render --out without a value", ("render", P, "--out"), True),
        ("render an unknown assembly", ("render", "nosuch", "--out", OUT), True),
        ("render ''", ("render", "", "--out", OUT), True),
        ("render '.'", ("render", ".", "--out", OUT), True),
        ("render ../..", ("render", "../..", "--out", OUT), True),
        ("render a folder", ("render", "{d}/problems", "--out", OUT), True),
        ("render the sketch PNG", ("render", "{d}/sketches/s.png", "--out", OUT), True),
        ("render a mesh", ("render", "{d}/parts/peg.stl", "--out", OUT), True),
        ("render nonexistent.json", ("render", "{d}/nonexistent.json", "--out", OUT), True),
        ("render --out = an existing file", ("render", P, "--poses", T, "--out", T), True),
        ("render --out = the problem itself", ("render", P, "--poses", T, "--out", P), True),
        ("render --out /dev/null", ("render", P, "--poses", T, "--out", "/dev/null"), True),
        ("render table --out = an existing file", ("render", "table", "--out", T), True),
        ("render --poses nonexistent", ("render", P, "--poses", "{d}/nothing.json", "--out", OUT), True),
        ("render --poses a folder", ("render", P, "--poses", "{d}/problems", "--out", OUT), True),
        ("render --poses the sketch PNG", ("render", P, "--poses", "{d}/sketches/s.png", "--out", OUT), True),
        ("render --poses a mesh", ("render", P, "--poses", "{d}/parts/peg.stl", "--out", OUT), True),
        ("render --overlay nonexistent", (*render, "--overlay", "{d}/nothing.png"), True),
        ("render --overlay the problem JSON", (*render, "--overlay", P), True),
        ("render --overlay a folder", (*render, "--overlay", "{d}/problems"), True),
        ("render table --size 64 --overlay a 224 px sketch", (*table, "--size", "64", "--overlay", "{d}/sketches/s.png"), True),
        ("render table --poses (ignored for an assembly)", ("render", "table", "--out", OUT, "--poses", T), None),
        ("render table --size 8", ("render", "table", "--out", OUT, "--size", "8"), None),
        ("render table --no-hidden --size 16", ("render", "table", "--out", OUT, "--size", "16", "--no-hidden"), None),
        ("solve without --out", ("solve", P), True),
        ("solve nonexistent.json", ("solve", "{d}/nonexistent.json", "--out", "{d}/out/r.json"), True),
        ("solve the sketch PNG", ("solve", "{d}/sketches/s.png", "--out", "{d}/out/r.json"), True),
        ("solve a mesh", ("solve", "{d}/parts/peg.stl", "--out", "{d}/out/r.json"), True),
        ("solve a folder", ("solve", "{d}/problems", "--out", "{d}/out/r.json"), True),
        ("solve --seed abc", (*solve, "--seed", "abc"), True),
        ("solve --model nonexistent --method agent", (*solve, "--method", "agent", "--model", "{d}/nothing.zip"), True),
        ("solve --model the problem file", (*solve, "--method", "agent", "--model", P), True),
        ("solve --model a folder", (*solve, "--method", "agent", "--model", "{d}/problems"), True),
        ("evaluate --only with no value", ("evaluate", "--only"), True),
        ("evaluate --only bogus", ("evaluate", "--only", "bogus", "--out", OUT), True),
        ("evaluate --only freecad bogus", ("evaluate", "--only", "freecad", "bogus", "--out", OUT), True),
        ("evaluate --episodes abc", (*ev[:-2], "--episodes", "abc"), True),
        ("evaluate --episodes -3", (*ev, "--episodes", "-3"), True),
        ("evaluate --episodes 0", (*ev, "--episodes", "0"), True),
        ("evaluate --episodes 10^30", (*ev, "--episodes", "1" + "0" * 30), True),
        ("evaluate --fine nonexistent", (*ev, "--fine", "{d}/nothing.zip"), True),
        ("evaluate --fine the problem file", (*ev, "--fine", P), True),
        ("evaluate --fine a folder", (*ev, "--fine", "{d}/problems"), True),
        ("evaluate --model nonexistent", (*ev, "--model", "{d}/nothing.zip"), True),
        ("evaluate --model a folder without model.zip", (*ev, "--model", "{d}/problems"), True),
        ("evaluate --model the problem file", (*ev, "--model", P), True),
        ("evaluate --out = an existing file", (*ev[:-2], "--out", T), True),
        ("evaluate --runs nonexistent", (*ev, "--runs", "{d}/nothing"), None),
        ("evaluate --freecad = a file", (*ev[:-4], "--freecad", T, "--episodes", "1"), None),
        ("train without a config", ("train",), True),
        ("train an unknown bundled config", ("train", "nosuch"), True),
        ("train ''", ("train", ""), True),
        ("train a problem JSON", ("train", P, "--run", "{d}/run", "--timesteps", "0"), True),
        ("train the sketch PNG", ("train", "{d}/sketches/s.png", "--run", "{d}/run"), True),
        ("train agent_stage1 --device tpu", ("train", "agent_stage1", "--device", "tpu"), True),
        ("train agent_stage1 --timesteps abc", ("train", "agent_stage1", "--timesteps", "abc"), True),
        ("train --run = an existing file", ("train", "{d}/c.yaml", "--run", T, "--timesteps", "0"), True),
        ("train --timesteps -5", (*cfg[:-2], "--timesteps", "-5"), True),
        ("train --ship = an existing file", (*cfg, "--ship", T), True),
        ("demo an unknown assembly", ("demo", "nosuch", "--no-video", "--out", OUT), True),
        ("demo --method bogus", ("demo", "plate_peg", "--method", "bogus", "--no-video", "--out", OUT), True),
        ("demo --out = an existing file", ("demo", "nosuch", "--no-video", "--out", T), True),
    ]
    for size in ("-3", "0", "1", "7", "4097", "100000", "abc", "2.5", "", "1e3", "9" * 30):
        v.append((f"render --size {size!r}", (*render, "--size", size), size != "1e3" or None))
        v.append((f"render table --size {size!r}", ("render", "table", "--out", OUT, "--size", size), True))
    for size in ("8", "9", "13", "31", "1000"):  # valid, odd: the sketch is resampled to it
        v.append((f"render --size {size}", (*render, "--size", size), None))
        v.append((f"render --size {size} --overlay the sketch", (*render, "--size", size, "--overlay", SKETCH), None))
    for k in ("0", "-3", "abc", "1.5", "-" + "9" * 30):
        v.append((f"solve --lookahead {k}", (*solve, "--lookahead", k), True))
        v.append((f"evaluate --lookahead {k}", (*ev, "--lookahead", k), True))
        v.append((f"evaluate --fine-lookahead {k}", (*ev, "--fine-lookahead", k), True))
    for m in ("bogus", "", "AGENT", "agent+refine+x", "refine ", "agent,refine"):
        v.append((f"solve --method {m!r}", (*solve, "--method", m), True))
    return v


ARGV_VARIANTS = _argv_variants()
SLOW_ARGV_VARIANTS: list[tuple[str, tuple[str, ...], bool | None]] = [
    ("solve --out = an existing folder", (*solve_argv()[:2], "--out", "{d}/problems", "--method", "refine"), True),
    ("solve --out = the problem itself", (*solve_argv()[:2], "--out", "{d}/problems/p.json", "--method", "refine"), True),
    ("solve --truth = the problem (no poses key)", (*solve_argv(), "--truth", "{d}/problems/p.json"), True),
    ("solve --truth nonexistent", (*solve_argv(), "--truth", "{d}/nothing.json"), True),
    ("render --size 4096", (*render_argv(), "--size", "4096"), None),
]
VOCAB = (
    "render",
    "solve",
    "list",
    "--out",
    "--poses",
    "--size",
    "--overlay",
    "--no-hidden",
    "-v",
    "--",
    "-",
    "",
    "table",
    "{d}/problems/p.json",
    "{d}/problems/truth.json",
    "{d}/sketches/s.png",
    "{d}/out",
    "-3",
    "0",
    "64",
    "--size=32",
    "--out={d}/out2",
    "-h",
)


@st.composite
def argv_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """Command lines: one bad item on a cheap command, or a few random tokens after `render`/`list`."""
    files = sample_files()
    files["c.yaml"] = ("bytes", encode(BASE_CONFIG, "yaml"))
    mode = draw(st.sampled_from(("variant",) * 4 + ("tokens",)))
    if mode == "tokens":
        head = draw(st.sampled_from(("render", "list", "bogus")))
        tokens = draw(st.lists(st.sampled_from(VOCAB), min_size=0, max_size=6))
        if "solve" in tokens:
            tokens.remove("solve")  # a valid `solve` would run the solver: not cheap
        argv = (head, *tokens)
        return make_case("argv", "tokens: " + " ".join(a.replace("{d}/", "") or "''" for a in argv), argv, files, None)
    pool = ARGV_VARIANTS + (SLOW_ARGV_VARIANTS if slow and draw(st.integers(0, 9)) == 0 else [])
    label, argv, expect = draw(st.sampled_from(pool))
    return make_case("argv", label, argv, files, expect)
