import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


@pytest.mark.slow  # ~45 s: a two-node Ray cluster started, one node killed mid-run
def test_a_batch_loses_nothing_when_a_node_dies(tmp_path):
    from cluster import run

    rec = run(problems=5, kill_after=1, port=6391, tmp=tmp_path)
    assert rec["all_ok"] and rec["rows_n"] == rec["results_n"] == 5
