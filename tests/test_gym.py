"""The Gymnasium environments: registered ids, spaces, termination, seeding, rendering."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import graspsuite.gym  # noqa: E402  pylint: disable=wrong-import-position
from gymnasium.utils.env_checker import check_env  # noqa: E402

from graspsuite import suite  # noqa: E402
from graspsuite.tasks.grasp import POLICY_OBSERVATION_LAYOUT  # noqa: E402


def test_one_id_per_task_and_mount():
  assert len(graspsuite.gym.ENV_IDS) == 2 * len(suite.ALL_TASKS)
  assert "graspsuite/Grasp-dynamic_regrasp-floating-v0" in graspsuite.gym.ENV_IDS
  assert all(name in gymnasium.registry for name in graspsuite.gym.ENV_IDS)


@pytest.mark.filterwarnings("ignore:.*infinity")
@pytest.mark.parametrize("name", graspsuite.gym.ENV_IDS)
def test_every_id_passes_the_gymnasium_env_checker(name):
  env = gymnasium.make(name)
  check_env(env.unwrapped, skip_render_check=True)
  assert env.observation_space.shape == (17,)
  np.testing.assert_array_equal(env.action_space.high, [1, 1, 1, 2, 2, 2])
  env.close()


def test_task_kwargs_pass_through_make_and_the_dict_observation_matches_the_flat_one():
  flat = gymnasium.make("graspsuite/Grasp-static-floating-v0", prop="can", noise_std=0.0,
                        partial_view=False)
  named = gymnasium.make("graspsuite/Grasp-static-floating-v0", prop="can", noise_std=0.0,
                         partial_view=False, dict_observation=True)
  assert flat.unwrapped.composer_env.task.prop.mass == pytest.approx(
      suite.load("grasp", "static", task_kwargs={"prop": "can"}).task.prop.mass)
  assert flat.unwrapped.composer_env.task.prop.mass != pytest.approx(
      suite.load("grasp", "static").task.prop.mass)
  a, _ = flat.reset(seed=4)
  b, _ = named.reset(seed=4)
  np.testing.assert_array_equal(a, np.concatenate([b[k] for k, _ in POLICY_OBSERVATION_LAYOUT]))


def test_seeded_resets_repeat_and_info_carries_the_terms_and_metrics():
  env = gymnasium.make("graspsuite/Grasp-train-floating-v0")
  first, _ = env.reset(seed=7)
  other, _ = env.reset(seed=8)
  again, _ = env.reset(seed=7)
  np.testing.assert_array_equal(first, again)
  assert not np.array_equal(first, other)
  _, reward, terminated, truncated, info = env.step(env.action_space.sample())
  assert set(info["reward_terms"]) == {"dist_tips", "vector", "contact", "topology", "collision",
                                       "obj_vel"}
  assert np.isfinite(reward) and not terminated and not truncated
  assert info["episode_metrics"]["scenario"] == "train"


def test_time_limit_truncates_and_a_failure_terminates():
  env = gymnasium.make("graspsuite/Grasp-static-floating-v0")
  env.reset(seed=0)
  steps, terminated, truncated = 0, False, False
  while not (terminated or truncated):
    _, _, terminated, truncated, _ = env.step(np.array([0, 0, 0, -2, -2, -2], np.float32))
    steps += 1
  assert truncated and not terminated and steps == 400
  env.reset(seed=0)
  task = env.unwrapped.composer_env.task
  task.place_prop(env.unwrapped.composer_env.physics, (1.5, 0.0), 0.0)  # out of the workspace
  _, _, terminated, truncated, info = env.step(np.zeros(6, np.float32))
  assert terminated and not truncated
  assert info["episode_metrics"]["terminated_by"] == "object_left_workspace"


def test_rgb_array_rendering(tmp_path):
  del tmp_path
  env = gymnasium.make("graspsuite/Grasp-static-floating-v0", render_mode="rgb_array",
                       width=64, height=48)
  env.reset(seed=0)
  try:
    frame = env.render()
  except Exception as error:  # pylint: disable=broad-except
    pytest.skip(f"no OpenGL backend for offscreen rendering: {error}")
  assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_the_stable_baselines3_example_trains_a_few_thousand_steps():
  pytest.importorskip("stable_baselines3")
  import runpy  # pylint: disable=import-outside-toplevel
  import pathlib  # pylint: disable=import-outside-toplevel
  example = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples" / "sb3_ppo.py"
  module = runpy.run_path(str(example))
  model, action = module["main"](timesteps=2048)
  assert model.num_timesteps >= 2048
  assert action.shape == (6,) and np.all(np.abs(action) <= [1, 1, 1, 2, 2, 2])
