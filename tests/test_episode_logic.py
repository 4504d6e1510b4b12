"""The episode's step bookkeeping on constructed states (no physics)."""

import numpy as np

from graspsuite.tasks import episode_logic as logic

BOUNDS = np.array([0.25, 0.90, -0.45, 0.45])
DT = 0.02
INSIDE = np.array([0.6, 0.0, 0.035])


def _episode(phases):
  """(counters, table) at the start of an episode of [(steps, kind)]."""
  counters, table = logic.new_state()
  for k, (steps, kind) in enumerate(phases):
    table[:, k] = (steps, kind)
  counters[logic.NUM_PHASES] = len(phases)
  counters[logic.REST_CENTRE_Z] = 0.035
  return counters, table


def _step(counters, table, stable=False, centre=INSIDE, arm=False, joint=False, collision=False):
  return logic.advance_episode(counters, table, stable, centre, arm, joint, collision, BOUNDS,
                               0.1, DT)


def test_the_stable_clock_starts_at_the_first_stable_step_and_stops_when_it_ends():
  counters, table = _episode([(10, logic.GRASP)])
  assert _step(counters, table) == (0, -1, False)
  _step(counters, table, stable=True)
  _step(counters, table, stable=True)
  assert counters[logic.STABLE_SINCE] == 2 * DT  # from its first stable step
  _step(counters, table)
  assert np.isnan(counters[logic.STABLE_SINCE])


def test_phases_end_after_their_steps_and_the_last_says_so():
  counters, table = _episode([(3, logic.GRASP), (2, logic.LIFT)])
  assert [_step(counters, table)[1] for _ in range(3)] == [-1, -1, 0]
  assert counters[logic.PHASE] == 1 and counters[logic.PHASE_STEP] == 0
  assert [_step(counters, table) for _ in range(2)] == [(0, -1, False), (0, 1, True)]
  assert counters[logic.STEP] == 5


def test_a_scored_phase_fails_when_the_object_drops_and_the_lift_does_not():
  low = np.array([0.6, 0.0, 0.035 + 0.05])  # 5 cm up: under the 10 cm of "held"
  counters, table = _episode([(5, logic.LIFT), (5, logic.SCORED)])
  assert _step(counters, table, centre=low) == (0, -1, False)  # lifting: not scored
  counters, table = _episode([(5, logic.SCORED)])
  assert _step(counters, table, centre=low)[0] == logic.DROPPED
  high = np.array([0.6, 0.0, 0.035 + 0.15])
  counters, table = _episode([(5, logic.SCORED)])
  assert _step(counters, table, centre=high)[0] == 0


def test_safety_checks_run_in_order_and_the_arm_checks_only_on_the_arm():
  outside = np.array([0.95, 0.0, 0.035])
  cases = [({"arm": True, "joint": True, "collision": True}, logic.JOINT_LIMIT),
           ({"arm": True, "collision": True}, logic.SELF_COLLISION),
           ({"arm": False, "joint": True, "collision": True}, 0),
           ({"centre": outside}, logic.LEFT_WORKSPACE)]
  for kwargs, want in cases:
    counters, table = _episode([(1, logic.GRASP)])
    failure, ended, _ = _step(counters, table, **kwargs)
    assert failure == want, kwargs
    assert ended == (-1 if want else 0)  # a failure ends no phase
  assert logic.FAILURES[logic.LEFT_WORKSPACE] == "object_left_workspace"
