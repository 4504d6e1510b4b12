"""agents.experiments.robustness: each point evaluated once with its factor fixed, CSV and figure."""

import csv

import pytest

from agents.evaluation.policies import SHIPPED_CHECKPOINT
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

  # Another checkpoint under the same label (a new shipped policy): its
  # points are measured again, and the old ones leave the CSV.
  calls.clear()
  monkeypatch.setattr(robustness, "policy_identity", lambda kind, checkpoint: "0123456789ab")
  assert robustness.main(["--policy", "shipped", "--factors", "finger_torque",
                          "--output", str(tmp_path), *ARGS]) == 0
  assert len(calls) == 2
  with (tmp_path / "robustness.csv").open() as stream:
    rows = list(csv.DictReader(stream))
  assert {r["checkpoint_sha256"] for r in rows} == {"0123456789ab"} and len(rows) == 4


def test_a_policy_is_named_by_its_checkpoint_digest(tmp_path):
  one, two = tmp_path / "one.pt", tmp_path / "two.pt"
  one.write_bytes(b"weights")
  two.write_bytes(b"other weights")
  assert robustness.policy_identity("trained", one) != robustness.policy_identity("trained", two)
  assert len(robustness.policy_identity("trained", one)) == robustness.SHA_LENGTH
  assert (robustness.policy_identity("trained", None)
          == robustness.policy_identity("trained", SHIPPED_CHECKPOINT))
  assert robustness.policy_identity("scripted", None) == "scripted"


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


def test_mass_friction_and_noise_move_together_through_the_middle_of_their_ranges():
  assert robustness.randomization_at("object_mass", 1.5) == {"object_mass": [1.5, 1.5]}
  middle = robustness.randomization_at("mass_friction_noise", 0.5)
  assert middle == {"object_mass": [1.25, 1.25], "friction": [pytest.approx(1.2)] * 2,
                    "key_point_noise": [0.03, 0.03]}
  assert robustness.randomization_at("mass_friction_noise", 1.0) == {
      "object_mass": [2.0, 2.0], "friction": [pytest.approx(0.4)] * 2,
      "key_point_noise": [0.06, 0.06]}


def test_the_figure_wraps_into_rows_of_panels(tmp_path):
  path = tmp_path / "robustness.csv"
  rows = [{"policy": "shipped", "factor": factor, "value": value, "row": row, "trials": 1,
           "seed": 1000, "lift": 1.0} for factor, values in robustness.SWEEP.items()
          for value in values[:2] for row in robustness.ROWS]
  robustness._append(path, rows)  # pylint: disable=protected-access
  robustness.plot(path, tmp_path / "robustness.png")
  from PIL import Image  # pylint: disable=import-outside-toplevel
  width, height = Image.open(tmp_path / "robustness.png").size
  lines = -(-len(robustness.SWEEP) // robustness.PANELS_A_ROW)
  assert lines == 2 and width == pytest.approx(3.6 * 5 * 110, rel=0.02)
  assert height == pytest.approx(3.2 * lines * 110, rel=0.02)
