"""The episode bookkeeping kernel, on constructed inputs, and a task's row of it."""

import numpy as np
import pytest

from graspsuite import suite
from graspsuite.tasks import episode_state as es
from graspsuite.tasks.grasp import HELD_HEIGHT, OBJECT_BOUNDS

DT = 0.02
RESTING = 0.025  # the object's centre height where it stood


def _state(n, phases, failure_event_time=None):
  state = es.EpisodeState(n)
  for i in range(n):
    state.start(i, phases, RESTING, failure_event_time)
  return state


def _step(state, stable=False, joint_limit=False, collision=False, check_robot=True,
          centre=(0.5, 0.0, RESTING), diverged=False, terms=None, weights=None, breaks=0):
  """One kernel call with the same inputs for every world; (reward, discount, last)."""
  n = state.num_worlds
  full = lambda value, dtype=np.bool_: np.full(n, value, dtype=dtype)  # noqa: E731
  terms = np.ones((n, 6)) if terms is None else np.tile(terms, (n, 1))
  weights = np.ones((n, 6)) if weights is None else np.tile(weights, (n, 1))
  reward, discount, last = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.bool_)
  es.advance_episodes(*state.fields(), DT, full(stable), full(breaks, np.int64),
                      full(joint_limit), full(collision),
                      check_robot, np.tile(np.asarray(centre, float), (n, 1)), OBJECT_BOUNDS,
                      HELD_HEIGHT, full(diverged), terms, weights, reward, discount, last)
  return reward[0], discount[0], bool(last[0])


def test_the_stable_grasp_starts_and_ends_with_the_test():
  state = _state(1, [("grasp", 10)])
  _step(state, stable=False)
  assert np.isnan(state.times[0, es.STABLE_SINCE])
  _step(state, stable=True)
  _step(state, stable=True)
  assert state.times[0, es.STABLE_SINCE] == pytest.approx(2 * DT)  # since step 2, not 3
  _step(state, stable=False)
  assert np.isnan(state.times[0, es.STABLE_SINCE])
  assert state.counters[0, es.STEP] == 4 and state.counters[0, es.PHASE_STEP] == 4


def test_phases_pass_in_turn_and_the_recovery_time_is_scored():
  # A re-grasp from t = 0: stable from step 2 of a 3-step grasp phase, then
  # a 1-step lift and a 2-step hold with the object up.
  state = _state(1, [("grasp", 3), ("lift", 1), ("hold", 2)], failure_event_time=0.0)
  up = (0.5, 0.0, RESTING + HELD_HEIGHT + 0.01)
  ends = [_step(state, stable=s, centre=c)[2] for s, c in
          [(False, up), (True, up), (True, up), (False, up), (False, up), (False, up)]]
  assert ends == [False] * 5 + [True]
  assert state.counters[0, es.PHASE_INDEX] == 2 and state.counters[0, es.FAILURE] == 0
  assert state.results[0].tolist() == [1, -1, -1]  # lift passed, shakes untested
  assert state.times[0, es.STABLE_GRASP_TIME] == pytest.approx(2 * DT)
  assert state.times[0, es.RECOVERY_TIME] == pytest.approx(2 * DT)


def test_an_object_that_sinks_in_a_scored_phase_is_dropped():
  state = _state(1, [("grasp", 1), ("lift", 1), ("shake_12", 5)], failure_event_time=0.0)
  up, sunk = (0.5, 0.0, RESTING + HELD_HEIGHT + 0.01), (0.5, 0.0, RESTING + HELD_HEIGHT)
  _step(state, stable=True, centre=up)
  _step(state, centre=sunk)  # the lift itself is not scored
  assert state.counters[0, es.FAILURE] == 0
  assert _step(state, centre=up) == (6.0, 1.0, False)
  reward, discount, last = _step(state, centre=sunk)
  assert (discount, last) == (0.0, True)
  assert state.counters[0, es.FAILURE] == es.DROPPED
  assert state.results[0].tolist() == [-1, 0, -1]
  assert np.isnan(state.times[0, es.RECOVERY_TIME])  # never finished
  assert reward == 6.0  # the step is still scored


@pytest.mark.parametrize("flags, check_robot, centre, failure", [
    ((True, True), True, (0.5, 0.0, 0.1), es.JOINT_LIMIT),  # the joint limit first
    ((False, True), True, (0.5, 0.0, 0.1), es.SELF_COLLISION),
    ((True, True), False, (0.5, 0.0, 0.1), es.NO_FAILURE),  # a floating mount has no arm
    ((False, False), True, (0.91, 0.0, 0.1), es.LEFT_WORKSPACE),
    ((False, False), True, (0.5, -0.46, 0.1), es.LEFT_WORKSPACE),
    ((False, False), True, (0.25, 0.45, 0.1), es.NO_FAILURE),  # the bounds are inside
])
def test_safety_and_the_workspace_end_the_episode(flags, check_robot, centre, failure):
  state = _state(1, [("grasp", 400)])
  _, discount, last = _step(state, joint_limit=flags[0], collision=flags[1],
                            check_robot=check_robot, centre=centre)
  assert state.counters[0, es.FAILURE] == failure
  assert (discount, last) == ((0.0, True) if failure else (1.0, False))
  assert es.FAILURE_NAMES[failure] in (None, "joint_limit", "self_collision",
                                       "object_left_workspace")


def test_the_reward_weighs_the_terms_and_diverged_physics_scores_nothing():
  state = _state(2, [("grasp", 400)])
  terms, weights = np.array([1.0, 2, 3, 4, 5, 6]), np.array([0.5, -1, 2, 0, 1, -2])
  assert _step(state, terms=terms, weights=weights) == (0.5 - 2 + 6 + 0 + 5 - 12, 1.0, False)
  assert es.weighted_reward(terms, weights) == 0.5 - 2 + 6 + 0 + 5 - 12
  assert _step(state, diverged=True, terms=terms, weights=weights) == (0.0, 0.0, True)
  assert state.counters[0, es.FAILURE] == es.PHYSICS


def test_the_time_limit_truncates_with_discount_one():
  state = _state(1, [("grasp", 2)])
  assert _step(state)[1:] == (1.0, False)
  assert _step(state)[1:] == (1.0, True)
  assert np.isnan(state.times[0, es.STABLE_GRASP_TIME])  # never stable


def test_an_episode_has_one_to_five_phases():
  state = es.EpisodeState(1)
  with pytest.raises(ValueError, match="1 to 5 phases"):
    state.start(0, [], RESTING)
  with pytest.raises(ValueError, match="at least 1"):
    es.EpisodeState(0)


def test_a_task_carries_its_running_episode_into_a_shared_state():
  env = suite.load("grasp", "shallow_regrasp", seed=3, task_kwargs={"mount": "floating"})
  env.reset()
  for _ in range(5):
    env.step(np.zeros(6))
  task = env.task
  before = task.episode_metrics
  shared = es.EpisodeState(3)
  task.use_episode_state(shared, 2)
  assert task.episode_state == (shared, 2)
  assert task.episode_metrics == before and shared.counters[2, es.STEP] == 5
  env.step(np.zeros(6))  # the task's own after-step now advances row 2
  assert shared.counters[2, es.STEP] == 6 and shared.counters[:2, es.STEP].tolist() == [0, 0]
  assert task.episode_metrics["failure_event_time"] == 0.0  # a re-grasp from the start


def test_pushes_act_over_whole_control_steps_and_add_up():
  # Two pushes from 0.1 s for 0.3 s and from 0.2 s for 0.3 s: steps 5-19
  # and 10-24 at 50 Hz, both in steps 10-19.
  state = es.EpisodeState(1)
  state.start(0, [("grasp", 400)], RESTING)
  state.add_push(0, 0.1, 0.3, np.array([5.0, 0.0, 0.0]))
  state.add_push(0, 0.2, 0.3, np.array([0.0, -8.0, 1.0]))
  force = np.empty(3)
  acting = {}
  for step in range(30):
    es.push_force(step, DT, state.push_starts[0], state.push_durations[0], state.push_forces[0],
                  state.counters[0, es.NUM_PUSHES], force)
    acting[step] = tuple(force)
  assert [s for s in acting if acting[s][0]] == list(range(5, 20))
  assert [s for s in acting if acting[s][1]] == list(range(10, 25))
  assert acting[12] == (5.0, -8.0, 1.0) and acting[4] == (0.0, 0.0, 0.0)
  assert [start for start, _, _ in state.push_log(0)] == [0.1, 0.2]
  for _ in range(es.MAX_PUSHES - 2):
    state.add_push(0, 1.0, 0.3, np.zeros(3))
  with pytest.raises(ValueError, match="at most 32 pushes"):
    state.add_push(0, 1.0, 0.3, np.zeros(3))
  state.start(0, [("grasp", 400)], RESTING)
  assert state.push_log(0) == []


def test_the_batch_writes_each_worlds_push_on_its_own_body():
  state = es.EpisodeState(2)
  for i in range(2):
    state.start(i, [("grasp", 400)], RESTING)
  state.add_push(1, 0.0, 0.3, np.array([0.0, 6.0, 0.0]))
  state.counters[:, es.STEP] = 3
  xfrc = [np.full((4, 6), 7.0), np.full((5, 6), 7.0)]
  from numba import typed
  es.apply_pushes_of_worlds(state.counters, *state.pushes(), DT, typed.List(xfrc),
                            np.array([2, 4]))
  assert xfrc[0][2].tolist() == [0.0, 0.0, 0.0, 7.0, 7.0, 7.0]  # torques left alone
  assert xfrc[1][4].tolist() == [0.0, 6.0, 0.0, 7.0, 7.0, 7.0]
  assert (xfrc[1][:4] == 7.0).all()


def test_a_stable_grasp_may_outlast_short_breaks_of_its_test():
  # Two steps of breaks allowed: a 2-step break keeps the grasp's start, a
  # 3-step break ends it; a grasp phase that ends inside a break keeps it.
  state = _state(1, [("grasp", 12)])
  for stable in [False, True, True, False, False, True]:
    _step(state, stable=stable, breaks=2)
  assert state.times[0, es.STABLE_SINCE] == pytest.approx(2 * DT)
  for stable in [False, False, False]:
    _step(state, stable=stable, breaks=2)
  assert np.isnan(state.times[0, es.STABLE_SINCE])
  for stable in [True, False, False]:
    _step(state, stable=stable, breaks=2)
  assert state.times[0, es.STABLE_GRASP_TIME] == pytest.approx(10 * DT)


def test_a_task_takes_the_break_steps_and_refuses_bad_ones():
  from graspsuite.tasks.grasp import STABLE_BREAK_STEPS
  assert STABLE_BREAK_STEPS == 2  # the protocol's 40 ms (docs/tasks.md)
  assert suite.load("grasp", "static", seed=0).task.stable_break_steps == 2
  env = suite.load("grasp", "static", seed=0, task_kwargs={"stable_break_steps": 0})
  assert env.task.stable_break_steps == 0
  for bad in (-1, 1.5):
    with pytest.raises(ValueError, match="stable_break_steps"):
      suite.load("grasp", "static", seed=0, task_kwargs={"stable_break_steps": bad})


@pytest.mark.parametrize("breaks", [0, 1, 2, 5])
def test_the_stable_grasp_start_is_rescored_from_the_tests_as_the_kernel_times_it(breaks):
  # Random per-step tests with runs of passes and failures, one reset (a
  # move-out push at step 60): the rescoring gives the kernel's start.
  rng = np.random.default_rng(7 + breaks)
  for trial in range(20):
    tests = np.repeat(rng.random(40) < 0.6, rng.integers(1, 8, 40))[:100]
    reset_step = 60 if trial % 2 else None
    state = _state(1, [("grasp", len(tests))])
    for step, passed in enumerate(tests, start=1):
      if step == reset_step:
        state.times[0, es.STABLE_SINCE] = np.nan  # as GraspTask's move-out does
      _step(state, stable=bool(passed), breaks=breaks)
    kernel = state.times[0, es.STABLE_GRASP_TIME]
    runs = es.stable_runs(tests)
    assert sum(steps for _, steps in runs) == len(tests)
    start = es.stable_grasp_start(runs, breaks, DT,
                                  reset_time=None if reset_step is None else reset_step * DT)
    assert (start is None) == bool(np.isnan(kernel))
    if start is not None:
      assert start == kernel


def test_a_tolerance_bridges_only_breaks_up_to_its_length():
  runs = [[0, 10], [1, 20], [0, 2], [1, 5]]  # a two-step break at steps 31-32
  assert es.stable_grasp_start(runs, 0, DT) == pytest.approx(33 * DT)
  assert es.stable_grasp_start(runs, 1, DT) == pytest.approx(33 * DT)
  assert es.stable_grasp_start(runs, 2, DT) == pytest.approx(11 * DT)
  assert es.stable_grasp_start([[1, 10], [0, 3]], 2, DT) is None  # ended in a longer break
  assert es.stable_grasp_start([[1, 10], [0, 3]], 3, DT) == pytest.approx(DT)
  assert es.stable_runs([True, True, False, True]) == [[1, 2], [0, 1], [1, 1]]
