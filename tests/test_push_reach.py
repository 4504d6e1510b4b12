"""agents.experiments.push_reach: the dynamic rows' push on a passive hand, the
reach from rest, and a policy's trials counted by class."""

import csv
import json

import numpy as np
import pytest

from agents.experiments import push_reach
from graspsuite.tasks.grasp import OBJECT_BOUNDS_X, OBJECT_BOUNDS_Y

SEEDS = [1000, 1001, 1002]


@pytest.fixture(scope="module")
def rests_8n():
  return push_reach.passive_rests("dynamic_8n", SEEDS, mount="floating", progress=False)


def test_the_8n_push_slides_the_cube_ten_times_as_far_as_the_5n_push(rests_8n):
  rests_5n = push_reach.passive_rests("dynamic_5n", SEEDS, mount="floating", progress=False)
  assert [r["left"] for r in rests_8n] == [True, False, False]
  for push8, push5 in zip(rests_8n, rests_5n):
    np.testing.assert_allclose(push8["start"], push5["start"])  # the same draws
    slide5 = np.linalg.norm(push5["end"] - push5["start"])
    assert not push5["left"] and 0.015 < slide5 < 0.06, slide5  # 5 N against 4.5 N: 3 cm
    if not push8["left"]:  # 8 N: about 0.31 m
      assert 0.25 < np.linalg.norm(push8["end"] - push8["start"]) < 0.4
  (x, y), (x0, x1), (y0, y1) = rests_8n[0]["end"], OBJECT_BOUNDS_X, OBJECT_BOUNDS_Y
  assert not (x0 <= x <= x1 and y0 <= y <= y1)  # where it left: just past the bounds


def test_a_heavier_cube_slides_less_under_the_same_push():
  heavy = push_reach.passive_rests("dynamic_8n", SEEDS[1:], mount="floating",
                                   world={"object_mass": 1.3}, progress=False)
  nominal = push_reach.passive_rests("dynamic_8n", SEEDS[1:], mount="floating", progress=False)
  for a, b in zip(heavy, nominal):
    assert (np.linalg.norm(a["end"] - a["start"])
            < 0.5 * np.linalg.norm(b["end"] - b["start"]))


class _Still:
  """A policy that holds the hand still with its fingers open."""
  def reset(self):
    pass

  def __call__(self, observation):
    del observation
    return push_reach.PASSIVE_ACTION


def test_a_rest_is_in_reach_where_the_policy_lifts_the_object_stood_there(rests_8n):
  stays = dict(rests_8n[1], end=rests_8n[1]["start"])
  lifted = push_reach.lifts_from_rest(_Still(), [rests_8n[0], stays], mount="floating",
                                      progress=False)
  assert lifted == {SEEDS[1]: False}  # open fingers, no grasp; the one that left is skipped
  rows = push_reach.classify([rests_8n[0], stays], lifted)
  assert [r["class"] for r in rows] == ["left", "out_of_reach"]
  assert rows[1]["slide"] == 0.0
  assert [r["class"] for r in push_reach.classify(rests_8n)] == ["left", "stays", "stays"]


def _trial(seed, lift, why=None):
  return {"row": "dynamic_8n", "prop": None, "seed": seed, "lift": lift, "terminated_by": why}


def test_a_policys_trials_counted_by_class_and_outcome():
  rows = [{"seed": s, "class": c, "slide": 0.1 * s} for s, c in
          ((1, "left"), (2, "in_reach"), (3, "in_reach"), (4, "out_of_reach"))]
  trials = {1: _trial(1, False, "object_left_workspace"), 2: _trial(2, True),
            3: _trial(3, False, "dropped"), 4: _trial(4, True)}
  table = push_reach.cross_table(rows, trials)
  assert table == {"left": {"left the workspace": 1}, "in_reach": {"lifted": 1, "dropped": 1},
                   "out_of_reach": {"lifted": 1}}
  text = push_reach.markdown(rows, "dynamic_8n", "mine", {"mine": table}, {"friction": 1.2})
  assert "friction ×1.2" in text and "| 1 | 1 | 2 | 0.250 / 0.400 |" in text
  assert "mine: 2 of 4 lifted" in text
  assert "| in reach | 2 | 1 | 1 | 0 |" in text  # lifted, dropped, left the workspace
  with pytest.raises(ValueError, match="lacks seeds"):
    push_reach.cross_table(rows + [{"seed": 9, "class": "left"}], trials)


def test_the_command_writes_the_table_and_figure_and_refuses_bad_input(tmp_path, capsys):
  evaluation = tmp_path / "evaluation.json"
  evaluation.write_text(json.dumps({"trials": [_trial(1000, False, "dropped"),
                                               _trial(1000, True) | {"row": "static"}]}))
  out = tmp_path / "out"
  assert push_reach.main(["--trials", "1", "--mount", "floating", "--no-progress",
                          "--output", str(out), "--evaluation", f"mine={evaluation}"]) == 0
  with open(out / "push_reach.csv", encoding="utf-8") as stream:
    rows = list(csv.DictReader(stream))
  assert [int(r["seed"]) for r in rows] == [1000] and rows[0]["class"] == "left"
  assert "mine: 0 of 1 lifted" in (out / "push_reach.md").read_text()
  assert (out / "push_reach.png").stat().st_size > 10_000
  assert push_reach.main(["--trials", "2", "--mount", "floating", "--no-progress", "--no-reach",
                          "--world", "friction=1.2", "--output", str(out)]) == 0
  # a grippier floor keeps seed 1000's cube, which leaves at nominal friction
  assert "| 0 | 2 |" in (out / "push_reach.md").read_text()  # left, stays
  for argv, message in ((["--evaluation", f"mine={tmp_path / 'none.json'}"], "no evaluation"),
                        (["--world", "gravity=2"], "FACTOR=VALUE"),
                        (["--world", "friction=high"], "must be a number")):
    with pytest.raises(SystemExit) as exit_info:
      push_reach.parse_args(argv)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
