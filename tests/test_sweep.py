"""agents.experiments.sweep: seeds trained and evaluated once, a killed sweep continued, settings kept."""

import json

import pytest

pytest.importorskip("torchrl")

from agents.experiments import sweep  # pylint: disable=wrong-import-position
from tests.test_ppo import TINY  # pylint: disable=wrong-import-position

ARGS = ["--frames", "200", "--rows", "static", "--arm-trials", "1", "--floating-trials", "1",
        "--workers", "1", "--no-progress"]


def test_a_sweep_trains_evaluates_and_compares_then_reruns_without_work(tmp_path, capsys):
  root = str(tmp_path)
  assert sweep.main(["tiny", *TINY, "--seeds", "0", "--root", root, *ARGS]) == 0
  run = tmp_path / "tiny" / "seed_0"
  out = capsys.readouterr().out
  assert "arm mount" in out and "| tiny | static | 1 x 1 |" in out
  for name in ("checkpoint.pt", "progress.csv", "eval_arm/evaluation.json",
               "eval_floating/evaluation.json"):
    assert (run / name).is_file(), name
  arm = json.loads((run / "eval_arm" / "evaluation.json").read_text())["summary"]
  assert arm["task_kwargs"] == {"mount": "arm"} and arm["rows"]["static"]["trials"] == 1
  assert (tmp_path / "tiny" / "comparison_arm.png").stat().st_size > 10_000
  stamps = {p: p.stat().st_mtime_ns for p in (run / "checkpoint.pt",
                                              run / "eval_arm" / "evaluation.json")}

  # Again with the same arguments: nothing is trained or evaluated anew.
  assert sweep.main(["tiny", *TINY, "--seeds", "0", "--root", root, *ARGS]) == 0
  assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())
  log = (tmp_path / "tiny" / "sweep.log").read_text().splitlines()
  assert sum("evaluated" in line for line in log) == 2  # arm and floating, once each
  assert [line.split(" ", 2)[2] for line in log if "trained" in line] == [
      "seed 0: trained (200 frames)"] * 2
  capsys.readouterr()

  # Other settings under the same name are refused; --against names a sweep to compare with.
  assert sweep.main(["tiny", *TINY, "ppo.lr=1e-4", "--seeds", "0", "--root", root, *ARGS]) == 2
  assert "other settings (overrides differ)" in capsys.readouterr().err
  assert sweep.main(["other", *TINY, "--seeds", "0", "--root", root, "--against", "missing",
                     *ARGS]) == 2
  assert "no sweep 'missing'" in capsys.readouterr().err and not (tmp_path / "other").exists()


def test_bad_arguments_are_refused_before_any_work(tmp_path):
  with pytest.raises(SystemExit):
    sweep.main(["x", "--root", str(tmp_path), "--arm-trials", "0", "--floating-trials", "0"])
  with pytest.raises(SystemExit):
    sweep.main(["x", "not-an-override", "--root", str(tmp_path)])
  assert not (tmp_path / "x").exists()
