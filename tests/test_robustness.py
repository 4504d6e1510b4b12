"""agents.experiments.robustness: each point evaluated once with its factor fixed, CSV and figure."""

import csv

import pytest

from agents.experiments import robustness

ARGS = ["--trials", "1", "--workers", "1", "--mount", "floating", "--no-progress"]


def test_a_sweep_fixes_each_factor_value_and_reruns_without_work(tmp_path, monkeypatch):
  monkeypatch.setitem(robustness.SWEEP, "finger_torque", (0.6,))
  assert robustness.main(["--policy", "shipped", "--factors", "finger_torque",
                          "--output", str(tmp_path), *ARGS]) == 0
  with (tmp_path / "robustness.csv").open() as stream:
    rows = list(csv.DictReader(stream))
  assert [(r["factor"], float(r["value"]), r["row"]) for r in rows] == [
      ("finger_torque", 0.6, row) for row in robustness.ROWS]
  assert all(r["policy"] == "shipped" and r["trials"] == "1" and r["seed"] == "1000"
             and float(r["lift"]) in (0.0, 1.0) for r in rows)
  assert (tmp_path / "robustness.png").stat().st_size > 10_000

  # Again: every point is in the CSV, so nothing is evaluated; a new value is.
  calls = []
  def spy(kind, checkpoint, trials, seed, workers, rows, task_kwargs, **_):
    calls.append(task_kwargs)
    return {"rows": {row: {"lift": 0.5} for row in rows}}
  monkeypatch.setattr("agents.evaluation.protocol.evaluate", spy)
  assert robustness.main(["--policy", "shipped", "--factors", "finger_torque",
                          "--output", str(tmp_path), *ARGS]) == 0
  assert calls == []
  monkeypatch.setitem(robustness.SWEEP, "finger_torque", (0.6, 0.8))
  assert robustness.main(["--policy", "shipped", "--factors", "finger_torque",
                          "--output", str(tmp_path), *ARGS]) == 0
  assert calls == [{"mount": "floating", "test": "lift",
                    "randomization": {"finger_torque": [0.8, 0.8]}}]


@pytest.mark.parametrize("argv, message", [
    (["--policy", "mine"], "label=checkpoint"),
    (["--policy", "shipped", "shipped"], "share a label"),
    (["--seed", "10"], "1000 or more"),
    (["--trials", "0"], "at least 1"),
    (["--factors", "size"], "invalid choice"),
])
def test_bad_arguments_exit_2_with_the_reason(argv, message, capsys):
  with pytest.raises(SystemExit) as exit_info:
    robustness.parse_args(argv)
  assert exit_info.value.code == 2 and message in capsys.readouterr().err
