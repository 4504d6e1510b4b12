"""GraspEnvironment: one MuJoCo call per control step, same trajectories as composer's loop."""

import mujoco
import numpy as np
import pytest
from dm_control import composer

from graspsuite import suite


def _rollout(task, single_call, mount="arm", steps=120, seed=3, task_kwargs=None,
             configure=None):
  kwargs = {"mount": mount, **(task_kwargs or {})}
  env = suite.load("grasp", task, seed=seed, task_kwargs=kwargs,
                   environment_kwargs={"single_call_substeps": single_call})
  if configure is not None:
    configure(env)
  spec = env.action_spec()
  rng = np.random.default_rng(seed)
  timestep = env.reset()
  records = []
  for _ in range(steps):
    timestep = env.step(rng.uniform(spec.minimum, spec.maximum))
    observation = np.concatenate([np.ravel(v) for v in timestep.observation.values()])
    records.append((timestep.step_type, timestep.reward, timestep.discount, observation,
                    env.physics.data.qpos.copy(), env.physics.data.qvel.copy()))
    if timestep.last():
      env.reset()
  return env, records


def _assert_identical(a, b):
  assert len(a) == len(b)
  for (type_a, reward_a, discount_a, obs_a, qpos_a, qvel_a), (
      type_b, reward_b, discount_b, obs_b, qpos_b, qvel_b) in zip(a, b):
    assert type_a == type_b and reward_a == reward_b and discount_a == discount_b
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(qpos_a, qpos_b)
    np.testing.assert_array_equal(qvel_a, qvel_b)


@pytest.mark.parametrize("task,mount", [("train", "arm"), ("dynamic_regrasp", "floating"),
                                        ("close_finger_regrasp", "arm")])
def test_single_call_substeps_give_bitwise_identical_trajectories(task, mount):
  fast_env, fast = _rollout(task, True, mount)
  slow_env, slow = _rollout(task, False, mount)
  assert isinstance(fast_env, composer.Environment)
  assert fast_env.single_call_substeps and not slow_env.single_call_substeps
  _assert_identical(fast, slow)
  # The trajectory is not trivial: the arm moved and rewards varied.
  assert len({record[1] for record in fast}) > 10


def test_fast_path_is_one_mj_step_call_per_control_step(monkeypatch):
  env = suite.load("grasp", "static", seed=0)
  env.reset()
  calls = []
  original = mujoco.mj_step

  def counting(model, data, nstep=1):
    calls.append(nstep)
    return original(model, data, nstep)

  monkeypatch.setattr(mujoco, "mj_step", counting)
  for _ in range(5):
    env.step(np.zeros(6))
  # Legacy stepping: mj_step2 + mj_step(9) + mj_step1 per control step.
  assert calls == [9] * 5


def test_breakaway_and_per_substep_observables_take_composer_loop():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"breakaway": True})
  env.reset()
  assert env.task.substep_hooks_needed
  assert not env._substeps_unobserved()  # pylint: disable=protected-access

  def buffer_all_substeps(environment):
    observable = environment.task.observables["hand_yaw"]
    observable.buffer_size = 10  # one sample per substep
  env, fast = _rollout("static", True, steps=30, configure=buffer_all_substeps)
  _, slow = _rollout("static", False, steps=30, configure=buffer_all_substeps)
  assert not env.task.substep_hooks_needed
  # Each substep was observed: ten different headings while turning.
  env.step(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
  yaws = env.step(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])).observation["hand_yaw"]
  assert yaws.shape == (10, 1) and np.all(np.diff(yaws[:, 0]) > 0)
  _assert_identical(fast, slow)


@pytest.mark.parametrize("action", [np.full(6, np.nan), np.zeros(5), np.zeros((2, 6))])
def test_bad_actions_raise_a_clear_error(action):
  env = suite.load("grasp", "static", seed=0)
  env.reset()
  with pytest.raises(ValueError, match="6 finite numbers"):
    env.step(action)


def test_unstable_physics_ends_the_episode_and_says_so():
  env = suite.load("grasp", "train", seed=0, task_kwargs={"mount": "floating"})
  env.reset()
  for _ in range(3):
    env.step(np.zeros(6))
  env.physics.data.qvel[:] = 1e12  # an absurd velocity: MuJoCo flags the state invalid
  timestep = env.step(np.zeros(6))
  assert timestep.last() and timestep.discount == 0.0 and timestep.reward == 0.0
  assert env.task.episode_metrics["terminated_by"] == "physics" and env.task.physics_failed
  # The next episode starts clean.
  env.reset()
  assert not env.task.physics_failed
  assert np.isfinite(env.step(np.zeros(6)).reward)
