import json

from sketch2pose.training.runs import trim_log


def test_a_resume_drops_the_evaluations_it_redoes(tmp_path):
    log = tmp_path / "log.jsonl"
    recs = [
        {"timesteps": 0, "phase": "warm_start"},
        {"timesteps": 64, "phase": "eval"},
        {"timesteps": 128, "phase": "eval"},
        {"timesteps": 128, "phase": "final"},  # killed after the final evaluation, before the summary
    ]
    log.write_text("".join(json.dumps(r) + "\n" for r in recs) + '{"timesteps": 1')
    trim_log(log, warm_done=True, resumed_at=128)
    assert [json.loads(x) for x in log.read_text().splitlines()] == recs[:3]
    trim_log(log, warm_done=False, resumed_at=64)
    assert [json.loads(x) for x in log.read_text().splitlines()] == [recs[1]]
