"""The grasp phase's behaviour measures, on constructed steps and on a scripted trial."""

import json

import numpy as np
import pytest

from agents.evaluation.behaviour import MEASURES, grasp_phase_measures, mean_measures
from agents.evaluation.capabilities import capability_rates, marks
from agents.evaluation.protocol import evaluate


def _steps(count=100):
  """A reach, then a held grasp: the palm comes from 0.3 m to 0.04 m of the
  object by step 40, the fingers close from step 40 and the grasp holds from
  step 60; the object creeps at 0.02 m/s once held."""
  t = np.arange(count)
  palm = np.zeros((count, 3))
  palm[:, 0] = np.maximum(0.3 - 0.0065 * t, 0.04)
  centre = np.zeros((count, 3))
  velocity = np.zeros((count, 3))
  velocity[60:, 0] = 0.02
  angles = np.where(t[:, None] < 40, 0.1, 1.5) * np.ones((1, 3))
  counts = np.zeros((count, 2))
  counts[50:, 0] = 4  # the pads touch from step 50
  counts[45:50, 1] = 1  # an outer link touches, with the fingers closing
  counts[80:82, 1] = 1  # and again while a command opens them
  terms = np.zeros((count, 6))
  terms[50:, 3] = 0.5
  actions = np.ones((count, 6))
  actions[80:82, 3:] = -1.0
  stable = t >= 60
  return palm, centre, velocity, angles, counts, terms, actions, stable


def test_the_measures_read_reach_touch_speed_and_collisions_off_the_steps():
  measures = grasp_phase_measures(*_steps())
  assert set(measures) == set(MEASURES)
  assert measures["min_palm_distance"] == pytest.approx(0.04)
  assert measures["end_palm_distance"] == pytest.approx(0.04)
  assert measures["open_fingers_share"] == pytest.approx(0.40)  # steps 0-39
  assert measures["contact_regions_end"] == pytest.approx(4.0)  # the last 50 steps, all held
  assert measures["inside_share_end"] == pytest.approx(0.5)
  assert measures["object_speed_held"] == pytest.approx(0.02)
  assert measures["outer_contact_steps_opening"] == 2  # not the 5 steps while closing
  assert measures["grasped"] is True
  # A hand that never closes: no grasp, no speed held, the fingers open throughout.
  palm, centre, velocity, angles, counts, terms, actions, stable = _steps()
  caged = grasp_phase_measures(palm, centre, velocity, np.full_like(angles, 0.1), counts * 0,
                               terms, actions, np.zeros_like(stable))
  assert caged["grasped"] is False and caged["object_speed_held"] is None
  assert caged["open_fingers_share"] == 1.0 and caged["contact_regions_end"] == 0.0
  means = mean_measures([measures, caged])
  assert means["object_speed_held"] == pytest.approx(0.02)  # the one trial that held
  assert means["grasped"] == 0.5


def test_every_evaluation_trial_records_them(tmp_path):
  summary = evaluate("scripted", None, trials=1, seed=0, workers=1, rows=("static",),
                     plot=False, progress=False, task_kwargs={"test": "lift"}, output=tmp_path)
  record = json.loads((tmp_path / "evaluation.json").read_text())["trials"][0]
  behaviour = record["behaviour"]
  assert record["lift"] and behaviour["grasped"]
  assert behaviour["min_palm_distance"] < 0.10  # the scripted grasp reaches the cube
  assert behaviour["contact_regions_end"] >= 2 and behaviour["open_fingers_share"] < 0.5
  assert 0.0 <= behaviour["object_speed_held"] < 0.1
  assert summary["rows"]["static"]["behaviour"]["grasped"] == 1.0


def _trial(row, reach, grasped, lift, recovery=None):
  return {"row": row, "prop": None, "lift": lift, "recovery_time": recovery,
          "behaviour": {"min_palm_distance": reach, "grasped": grasped}}


def test_capabilities_are_rates_with_a_threshold():
  records = ([_trial("static", 0.05, True, True)] * 3 + [_trial("static", 0.20, False, False)]
             + [_trial("close_finger_regrasp", 0.04, True, True, 0.6),
                _trial("shallow_regrasp", 0.04, True, True, 2.5),  # recovered, too slowly
                _trial("shallow_regrasp", 0.04, True, False, None)]
             + [dict(_trial("static", 0.5, False, False), prop="can")])  # a prop: not a row's
  rates = capability_rates(records)
  assert rates == pytest.approx({"reach": 0.75, "grasp": 0.75, "regrasp": 1 / 3, "lift": 0.75})
  assert marks(rates) == {"reach": True, "grasp": True, "regrasp": False, "lift": True}
  assert capability_rates(records[:4])["regrasp"] is None  # no re-grasp trials: not measured
  assert marks({"reach": 0.5, "grasp": 0.49, "regrasp": None, "lift": 1.0}) == {
      "reach": True, "grasp": False, "regrasp": None, "lift": True}
