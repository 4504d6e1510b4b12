"""The batched backend: the composer environments' transitions, bit for bit."""

import numpy as np
import pytest

from graspsuite.batched import BatchedGraspEnvironment, SequentialWorlds
from graspsuite.batched import physics as physics_module
from graspsuite.batched.physics import MultiWorldStepper
from graspsuite.tasks.grasp import GRASP_STEPS


def _drive(worlds_a, worlds_b, steps, seed=0, forward_from=None, yaw_rates=None):
  """Steps both with the same actions; returns what the episodes went through.

  From step ``forward_from`` on, every hand drives forward at full speed
  with closed fingers (it pushes the object out of the workspace: a
  termination). ``yaw_rates``: each world's fixed yaw rate instead of a drawn one."""
  rng = np.random.default_rng(seed)
  n = worlds_a.num_worlds
  np.testing.assert_array_equal(worlds_a.reset(), worlds_b.reset())
  seen = {"terminated": 0, "truncated": 0, "initial_states": set(), "longest": 0, "pushes": 0}
  length = np.zeros(n, dtype=int)
  for t in range(steps):
    actions = rng.uniform(worlds_a.action_minimum, worlds_a.action_maximum, size=(n, 6))
    if yaw_rates is not None:
      actions[:, 2] = yaw_rates
    if forward_from is not None and t >= forward_from:
      actions[:, :3] = (1.0, 0.0, 0.0)
      actions[:, 3:] = 2.0
    a, b = worlds_a.step(actions), worlds_b.step(actions)
    for field in a._fields:
      np.testing.assert_array_equal(getattr(a, field), getattr(b, field),
                                    err_msg=f"{field} differs at step {t}")
    length += 1
    if a.last.any():
      for i in np.flatnonzero(a.last):
        task = worlds_a.tasks[i]
        assert task.episode_metrics == worlds_b.tasks[i].episode_metrics
        seen["initial_states"].add(str(task.episode_metrics["initial_state"]))
        seen["pushes"] += len(task.disturbance_log)
        seen["longest"] = max(seen["longest"], int(length[i]))
      seen["terminated"] += int(a.terminated.sum())
      seen["truncated"] += int((a.last & ~a.terminated).sum())
      length[a.last] = 0
      np.testing.assert_array_equal(worlds_a.reset(a.last), worlds_b.reset(b.last))
  return seen


def test_training_distribution_matches_composer_bit_for_bit():
  # Special initial states, pushes (half of them at t = 0), training lifts,
  # truncations and a termination, on the floating mount.
  kwargs = {"mount": "floating", "beta": 0.3, "lift_probability": 0.5, "train_hold_steps": 20,
            "train_push_at_start": 0.5}
  seen = _drive(SequentialWorlds("train", 4, seed=3, task_kwargs=kwargs),
                BatchedGraspEnvironment("train", 4, seed=3, task_kwargs=kwargs),
                steps=1300, forward_from=1000)
  assert seen["terminated"] >= 1 and seen["truncated"] >= 1
  assert {"random", "close_finger", "shallow"} <= seen["initial_states"]
  assert seen["pushes"] >= seen["terminated"] + seen["truncated"]  # one push an episode
  assert seen["longest"] > GRASP_STEPS  # an episode went on into the lift


def test_the_floating_yaw_stops_terminations_match_composer():
  # Each world turns at its own rate into a narrow stop: joint-limit ends, world by world.
  kwargs = {"mount": "floating", "floating_yaw_range": (-0.3, 0.3)}
  seen = _drive(SequentialWorlds("train", 3, seed=5, task_kwargs=kwargs),
                BatchedGraspEnvironment("train", 3, seed=5, task_kwargs=kwargs), steps=200,
                yaw_rates=(1.0, -0.5, 0.2))
  assert seen["terminated"] >= 8


@pytest.mark.parametrize("task", ["dynamic_regrasp", "dynamic_8n"])
def test_evaluation_rows_on_the_arm_match_composer(task):
  # The arm's IK, the move-out push (drawn mid-episode) and the initial push.
  kwargs = {"mount": "arm"}
  seen = _drive(SequentialWorlds(task, 2, seed=7, task_kwargs=kwargs),
                BatchedGraspEnvironment(task, 2, seed=7, task_kwargs=kwargs), steps=420)
  assert seen["terminated"] + seen["truncated"] >= 2


def test_worlds_with_different_props_match_composer_bit_for_bit():
  # A mixed training distribution: each world its own object (its own
  # compiled model), read in one call per object, stepped in one physics call.
  kwargs = {"mount": "arm", "lift_probability": 1.0, "train_hold_steps": 20}
  props = ["cube", "cylinder", "cube", "mustard_bottle"]
  batched = BatchedGraspEnvironment("train", 4, seed=3, task_kwargs=kwargs, props=props)
  seen = _drive(SequentialWorlds("train", 4, seed=3, task_kwargs=kwargs, props=props), batched,
                steps=300, forward_from=240)
  assert seen["terminated"] + seen["truncated"] >= 4
  assert batched.props == tuple(props)
  heights = [env.task.prop.half_extents[2] for env in batched.environments]
  assert heights == pytest.approx([0.035, 0.070, 0.035, 0.0955])  # each world its own object
  with pytest.raises(ValueError, match="one prop per world"):
    SequentialWorlds("train", 2, props=["cube"])


def test_diverged_physics_ends_the_episode_as_in_composer():
  a = SequentialWorlds("static", 2, seed=0, task_kwargs={"mount": "floating"})
  b = BatchedGraspEnvironment("static", 2, seed=0, task_kwargs={"mount": "floating"})
  a.reset(), b.reset()
  for worlds in (a, b):
    worlds.environments[1].physics.data.qvel[:] = 1e12  # world 1 blows up
  actions = np.zeros((2, 6))
  sa, sb = a.step(actions), b.step(actions)
  for field in sa._fields:
    np.testing.assert_array_equal(getattr(sa, field), getattr(sb, field))
  assert sb.physics_error.tolist() == [False, True]
  assert sb.last.tolist() == [False, True] and sb.discount[1] == 0.0
  assert b.tasks[1].episode_metrics["terminated_by"] == "physics"


def test_bad_use_is_refused_with_a_clear_error():
  with pytest.raises(ValueError, match="num_worlds"):
    BatchedGraspEnvironment("static", 0)
  worlds = BatchedGraspEnvironment("static", 2, task_kwargs={"mount": "floating"})
  with pytest.raises(RuntimeError, match="reset"):
    worlds.step(np.zeros((2, 6)))
  worlds.reset()
  with pytest.raises(ValueError, match="shape"):
    worlds.step(np.zeros((3, 6)))
  with pytest.raises(ValueError, match="mask"):
    worlds.reset(np.ones(3, dtype=bool))
  worlds.environments[0].physics.data.qvel[:] = 1e12
  assert worlds.step(np.zeros((2, 6))).last[0]
  with pytest.raises(RuntimeError, match="world 0"):
    worlds.step(np.zeros((2, 6)))


def test_worlds_with_substep_hooks_are_refused():
  # The breakaway clutch acts between substeps: one call per control step cannot.
  with pytest.raises(ValueError, match="composer backend"):
    BatchedGraspEnvironment("static", 1, task_kwargs={"mount": "floating", "breakaway": True})
  SequentialWorlds("static", 1, task_kwargs={"mount": "floating", "breakaway": True}).reset()


def test_stepper_checks_its_arguments():
  with pytest.raises(ValueError, match="one model per data"):
    MultiWorldStepper([], [], 10)


def test_serial_and_threaded_physics_calls_agree_with_dm_control():
  # Three copies of one state: dm_control's Physics.step, the stepper's
  # threaded call and its serial call give the same next state. (All three
  # are copies: on some machines a copy, stepped, differs from its original
  # by one ulp, whichever way either is stepped; copies agree bit for bit.)
  worlds = BatchedGraspEnvironment("static", 1, seed=0, task_kwargs={"mount": "floating"})
  worlds.reset()
  original = worlds.environments[0].physics
  original.data.qvel[:3] = (0.3, -0.2, 0.1)
  physics, *copies = [original.copy(share_model=True) for _ in range(3)]
  models = [c.model.ptr for c in copies]
  stepper = MultiWorldStepper(models, [c.data.ptr for c in copies], substeps=10)
  before = physics.data.qpos.copy()
  physics.step(10)
  stepper.advance(np.array([0]))
  stepper.advance_serial(np.array([1]))
  for other in copies:
    np.testing.assert_array_equal(other.data.qpos, physics.data.qpos)
    np.testing.assert_array_equal(other.data.qvel, physics.data.qvel)
    np.testing.assert_array_equal(other.data.sensordata, physics.data.sensordata)
  assert not np.array_equal(before, physics.data.qpos)  # the state moved


def test_one_physics_thread_steps_in_the_calling_thread(monkeypatch):
  # One thread: the worlds step in the caller, never through numba's pool;
  # more threads go through the pool. Both give dm_control's next state.
  worlds = BatchedGraspEnvironment("static", 1, seed=0, task_kwargs={"mount": "floating"})
  worlds.reset()
  original = worlds.environments[0].physics
  original.data.qvel[:3] = (0.3, -0.2, 0.1)
  reference, one, two = [original.copy(share_model=True) for _ in range(3)]
  reference.step(10)
  pool_calls = []
  parallel = physics_module._advance_parallel
  monkeypatch.setattr(physics_module, "_advance_parallel",
                      lambda *args: pool_calls.append(1) or parallel(*args))
  serial = MultiWorldStepper([one.model.ptr], [one.data.ptr], substeps=10, threads=1)
  assert serial.threads == 1
  serial.advance()
  assert pool_calls == []
  pooled = MultiWorldStepper([two.model.ptr], [two.data.ptr], substeps=10, threads=2)
  pooled.advance()
  assert pool_calls == ([1] if pooled.threads > 1 else [])  # numba's threads: one per core
  for stepped in (one, two):
    np.testing.assert_array_equal(stepped.data.qpos, reference.data.qpos)
    np.testing.assert_array_equal(stepped.data.qvel, reference.data.qvel)


def test_the_physics_threads_leave_torchs_thread_count_alone():
  torch = pytest.importorskip("torch")
  before = torch.get_num_threads()
  torch.set_num_threads(1)
  try:
    worlds = BatchedGraspEnvironment("train", 4, seed=0, task_kwargs={"mount": "floating"},
                                     physics_threads=2)
    worlds.reset()
    worlds.step(np.zeros((4, 6)))
    assert torch.get_num_threads() == 1
  finally:
    torch.set_num_threads(before)
