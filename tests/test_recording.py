"""The recorded physics calls replay as the run's own physics, bit for bit."""

import mujoco
import numpy as np
import pytest

from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.batched.recording import STATE, PhysicsCallRecorder, recorded_calls, replay

SUBSTEPS = 10  # 2 ms physics steps in a 20 ms control step


def _run(env, recorder, steps, rng):
  for _ in range(steps):
    actions = rng.uniform(env.action_minimum, env.action_maximum, (env.num_worlds, 6))
    out = env.step(actions, before_physics=recorder)
    if out.last.any():
      env.reset(out.last)


def _replays_match(recording):
  """Within each episode, each recorded input stepped by raw MuJoCo gives the
  next input's time, positions and velocities exactly; returns how many."""
  compared = 0
  for model, states in recording:
    stepped, expected = mujoco.MjData(model), mujoco.MjData(model)
    for before, after in zip(states[:-1], states[1:]):
      mujoco.mj_setState(model, stepped, before, STATE)
      mujoco.mj_step(model, stepped, SUBSTEPS)
      mujoco.mj_setState(model, expected, after, STATE)
      assert stepped.time == expected.time
      assert np.array_equal(stepped.qpos, expected.qpos)
      assert np.array_equal(stepped.qvel, expected.qvel)
      compared += 1
  return compared


@pytest.mark.parametrize("mount", ["floating", "arm"])
def test_replay_of_each_call_is_the_call(mount):
  env = BatchedGraspEnvironment("train", 3, seed=5, task_kwargs={"mount": mount},
                                props=["cube", "cube", "cylinder"])
  env.reset()
  recorder = PhysicsCallRecorder(env)
  _run(env, recorder, 12, np.random.default_rng(0))
  recording = recorder.recording()
  assert recorded_calls(recording) == 3 * 12
  assert _replays_match(recording) >= 3 * 11
  assert replay(recording, SUBSTEPS) > 0.0


def test_each_episode_keeps_its_own_model():
  """A randomised world's mass changes at reset; each episode's states are
  kept with that episode's model, and replay on it."""
  kwargs = {"mount": "floating", "randomization": {"object_mass": [0.5, 2.0]}}
  env = BatchedGraspEnvironment("train", 2, seed=1, task_kwargs=kwargs)
  env.reset()
  recorder = PhysicsCallRecorder(env)
  rng = np.random.default_rng(1)
  _run(env, recorder, 5, rng)
  env.reset()  # new episodes, new masses
  _run(env, recorder, 5, rng)
  recording = recorder.recording()
  assert [len(states) for _, states in recording] == [5, 5, 5, 5]  # world 0's two, world 1's two
  masses = [model.body_mass.sum() for model, _ in recording]
  assert masses[0] != pytest.approx(masses[1]) and masses[2] != pytest.approx(masses[3])
  assert _replays_match(recording) == 4 * 4


def test_a_step_calls_the_hook_once_before_the_physics():
  env = BatchedGraspEnvironment("train", 2, seed=0, task_kwargs={"mount": "floating"})
  env.reset()
  times = []
  def hook():
    times.append([world.physics.data.time for world in env.environments])
  env.step(np.zeros((2, 6)), before_physics=hook)
  env.step(np.zeros((2, 6)), before_physics=hook)
  assert times == [[0.0, 0.0], [pytest.approx(0.02)] * 2]
