"""Domain randomisation: each factor changes the world as stated, by seed, on either backend."""

import numpy as np
import pytest
from dm_control.composer.variation import distributions

from graspsuite import suite
from graspsuite.batched import BatchedGraspEnvironment, SequentialWorlds
from graspsuite.entities import props
from graspsuite.entities.barrett_constants import MAX_FINGER_TORQUE
from graspsuite.tasks.grasp import flat_policy_observation
from graspsuite.tasks.randomization import FACTORS, Randomization
from tests.test_batched import _drive

FLOATING = {"mount": "floating"}


def _env(task="static", seed=0, **randomization):
  return suite.load("grasp", task, seed=seed,
                    task_kwargs=dict(FLOATING, randomization=randomization))


def _reset(env):
  env.reset()
  return env


def _slide(env, force):
  """How far a horizontal ``force`` (N) for 0.3 s slides the free-standing
  object, planned as one of the task's own pushes (2 s in all)."""
  task, physics = env.task, env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  state, row = task.episode_state
  state.add_push(row, physics.time(), 0.3, np.array([force, 0.0, 0.0]))
  body = physics.bind(task.prop.root_body)
  start = body.xpos.copy()
  for _ in range(100):
    env.step(np.zeros(6))
  return float(np.linalg.norm(body.xpos - start))


@pytest.mark.parametrize("factors, force", [
    ({"object_mass": [2.0, 2.0]}, 8.0),    # 1.85 kg: 9.1 N of floor friction holds it
    ({"object_mass": [0.5, 0.5]}, 4.0),    # 0.46 kg: 4 N, which holds the nominal cube, slides it
    ({"friction": [0.5, 0.5]}, 5.0),       # the object's and the floor's 0.25
    ({"friction": [1.5, 1.5]}, 8.0),       # 0.75: 6.8 N, it slides less
])
def test_a_push_slides_the_varied_object_as_coulomb_friction_says(factors, force):
  slid = _slide(_reset(_env(**factors)), force)
  nominal = _slide(_reset(_env()), force)
  estimate, _ = props.push_slide_estimate(
      force, 0.3, factors.get("object_mass", [1.0])[0] * props.CUBE.mass,
      factors.get("friction", [1.0])[0] * props.PROP_FRICTION[0])
  if estimate <= 0.0:  # the push does not beat friction
    assert slid < 1e-3 < nominal
  else:
    assert slid == pytest.approx(estimate, rel=0.3)
    assert abs(slid - nominal) > 0.3 * nominal


def test_the_model_factors_scale_their_attributes_and_only_theirs():
  nominal = _reset(_env())
  varied = _reset(_env(object_mass=[1.5, 1.5], friction=[0.8, 0.8], finger_torque=[0.5, 0.5]))
  a, b = nominal.physics.model, varied.physics.model
  body = nominal.physics.bind(nominal.task.prop.root_body).element_id
  assert b.body_mass[body] == pytest.approx(1.5 * a.body_mass[body])
  np.testing.assert_allclose(b.body_inertia[body], 1.5 * a.body_inertia[body])
  others = np.arange(a.nbody) != body
  np.testing.assert_array_equal(b.body_mass[others], a.body_mass[others])
  np.testing.assert_allclose(b.geom_friction, 0.8 * a.geom_friction)
  fingers = nominal.physics.bind(nominal.task.hand.actuators).element_id
  np.testing.assert_allclose(b.actuator_gear[fingers], 0.5 * a.actuator_gear[fingers])
  np.testing.assert_allclose(b.actuator_forcerange[fingers], 0.5 * a.actuator_forcerange[fingers])
  arm = np.setdiff1d(np.arange(a.nu), fingers)
  np.testing.assert_array_equal(b.actuator_gear[arm], a.actuator_gear[arm])
  # Episode after episode the draw scales the nominal value, not the last one.
  varied.reset()
  assert varied.physics.model.body_mass[body] == pytest.approx(1.5 * a.body_mass[body])


def test_a_varied_model_has_the_constants_of_its_masses_and_gears():
  nominal = _reset(_env())
  heavy = _reset(_env(object_mass=[2.0, 2.0], finger_torque=[0.5, 0.5]))
  a, b = nominal.physics.model, heavy.physics.model
  body = nominal.physics.bind(nominal.task.prop.root_body).element_id
  # A free body's translational inverse weight is one over its mass.
  assert a.body_invweight0[body, 0] == pytest.approx(1.0 / a.body_mass[body], rel=1e-3)
  assert b.body_invweight0[body, 0] == pytest.approx(1.0 / b.body_mass[body], rel=1e-3)
  dofs = np.flatnonzero(a.dof_bodyid == body)
  np.testing.assert_allclose(b.dof_invweight0[dofs[:3]], 0.5 * a.dof_invweight0[dofs[:3]],
                             rtol=1e-3)
  # The fingers' acceleration gains scale with their gears.
  fingers = nominal.physics.bind(nominal.task.hand.actuators).element_id
  np.testing.assert_allclose(b.actuator_acc0[fingers], 0.5 * a.actuator_acc0[fingers], rtol=1e-6)
  # Recomputed on scratch data: the episode keeps its placement (mj_setConst
  # on the world's own data would have put it back to qpos0).
  assert np.abs(heavy.physics.data.qpos - b.qpos0).max() > 0.05


def test_object_size_scales_the_geometry_at_the_same_mass():
  nominal = _reset(_env())
  varied = _reset(_env(object_size=[1.2, 1.2], object_mass=[1.5, 1.5]))
  a, b = nominal.physics.model, varied.physics.model
  geom = nominal.physics.bind(nominal.task.prop.geoms[0]).element_id
  body = nominal.physics.bind(nominal.task.prop.root_body).element_id
  np.testing.assert_allclose(b.geom_size[geom], 1.2 * a.geom_size[geom])
  assert b.geom_rbound[geom] == pytest.approx(1.2 * a.geom_rbound[geom])
  np.testing.assert_allclose(b.geom_aabb[geom], 1.2 * a.geom_aabb[geom])
  assert b.body_mass[body] == pytest.approx(1.5 * a.body_mass[body])  # the mass factor's alone
  np.testing.assert_allclose(b.body_inertia[body], 1.5 * 1.2 ** 2 * a.body_inertia[body])
  others = np.arange(a.ngeom) != geom
  np.testing.assert_array_equal(b.geom_size[others], a.geom_size[others])
  np.testing.assert_allclose(varied.task.object_half_extents,
                             1.2 * np.array(props.CUBE.half_extents))


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_a_resized_cube_stands_on_the_floor_and_its_key_points_span_it(scale):
  env = _reset(_env(object_size=[scale, scale]))
  task, physics = env.task, env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  body = physics.bind(task.prop.root_body)
  for _ in range(25):  # half a second, hands off
    env.step(np.zeros(6))
  half = scale * props.CUBE_SIDE / 2
  # Resting on its (resized) collision box: no sinking, no drop.
  assert body.xpos[2] == pytest.approx(half, abs=1.5e-3)
  points = task.key_points(physics)
  np.testing.assert_allclose(points.max(axis=0) - points.min(axis=0), 2 * half, atol=1e-3)


def test_object_size_is_refused_for_a_mesh_prop():
  randomization = Randomization({"object_size": [0.9, 1.1]})
  with pytest.raises(ValueError, match="needs a primitive prop"):
    randomization.bind(None, [], [], [], prop_scalable=False)


def test_a_weaker_hand_squeezes_with_the_scaled_torque_limit():
  forces = {}
  for scale in (1.0, 0.5):
    env = _reset(_env(finger_torque=[scale, scale]))
    physics = env.physics
    env.task.place_prop(physics, (0.8, 0.0), 0.0)  # out of the way: the fingers close on nothing
    for _ in range(30):
      env.step(np.array([0.0, 0.0, 0.0, 2.0, 2.0, 2.0]))  # full closing torque
    forces[scale] = physics.bind(env.task.hand.actuators).force.copy()
  np.testing.assert_allclose(forces[1.0], MAX_FINGER_TORQUE)
  np.testing.assert_allclose(forces[0.5], 0.5 * MAX_FINGER_TORQUE)


def test_push_and_noise_factors_set_the_episodes_push_and_sigma():
  env = _reset(_env("dynamic_5n", push_force=[0.5, 0.5], key_point_noise=[0.06, 0.06]))
  (_, _, force), = env.task.disturbance_log  # the dynamic row's one push
  assert np.linalg.norm(force) == pytest.approx(2.5)  # 5 N x 0.5
  noise, noisy = env.task.draw_perception_noise()
  assert noisy and np.std(noise) == pytest.approx(0.06, rel=0.35)
  nominal = _reset(_env("dynamic_5n"))
  (_, _, force), = nominal.task.disturbance_log
  assert np.linalg.norm(force) == pytest.approx(5.0)
  assert np.std(nominal.task.draw_perception_noise()[0]) == pytest.approx(0.02, rel=0.35)


def test_the_visible_point_count_sets_the_partial_view():
  views = {}
  for count in (4, 13):
    env = _env(visible_key_points=[count, count], key_point_noise=[0.0, 0.0])
    observation = env.reset().observation
    assert env.task.episode_perception.num_visible == count
    views[count] = np.asarray(observation["object_position"])
  assert np.abs(views[4] - views[13]).max() > 1e-3  # 4 points: another centre
  noisy = _reset(_env(visible_key_points=[5, 5]))
  noise, drawn = noisy.task.draw_perception_noise()
  assert drawn and noise.shape == (5, 3)


def _run(env, actions):
  """The flat policy observations of ``env`` from its reset through ``actions``."""
  seen = [flat_policy_observation(env.reset().observation)]
  for action in actions:
    seen.append(flat_policy_observation(env.step(action).observation))
  return np.array(seen)


def _hand_closing_actions(steps=25):
  """Drive forward and close the fingers, then turn: commands that change every step."""
  t = np.arange(steps)[:, None]
  return np.hstack([np.full((steps, 1), 0.1), 0.05 * np.sin(t), 0.3 * np.cos(t),
                    np.tile([1.5, 1.0, 0.5], (steps, 1))])


def test_action_latency_carries_out_each_command_that_many_steps_late():
  commands = _hand_closing_actions()
  late = _run(_env(action_latency=[3, 3]), commands)
  # The same world carrying out, at once, the neutral action three times, then the commands.
  at_once = _run(_env(action_latency=[0, 0]), np.vstack([np.zeros((3, 6)), commands[:-3]]))
  np.testing.assert_array_equal(late, at_once)
  assert np.abs(late - _run(_env(action_latency=[0, 0]), commands)).max() > 0.05


def test_observation_latency_shows_the_state_of_that_many_steps_before():
  commands = _hand_closing_actions()
  late = _run(_env(observation_latency=[3, 3]), commands)
  now = _run(_env(observation_latency=[0, 0]), commands)  # the same world, the same draws
  np.testing.assert_array_equal(late[3:], now[:-3])
  np.testing.assert_array_equal(late[:4], np.tile(now[0], (4, 1)))  # the first state at first
  assert np.abs(late - now).max() > 0.05


def test_draws_repeat_by_seed_and_differ_between_episodes_and_seeds():
  ranges = {"object_mass": [0.5, 2.0], "friction": [0.4, 2.0], "finger_torque": [0.6, 1.0],
            "push_force": [0.5, 1.5], "key_point_noise": [0.0, 0.06],
            "visible_key_points": [4, 13], "action_latency": [0, 3],
            "observation_latency": [0, 3], "object_size": [0.8, 1.2]}
  def draws(seed, episodes=3):
    env = _env("train", seed=seed, **ranges)
    values = []
    for _ in range(episodes):
      env.reset()
      values.append(env.task.randomization.values)
    return values
  first, again, other = draws(4), draws(4), draws(5)
  assert first == again
  assert first != other and first[0] != first[1]
  assert set(first[0]) == set(FACTORS)
  for values in first + other:
    for name, (low, high) in ranges.items():
      assert low <= values[name] <= high


def test_without_factors_nothing_is_drawn():
  random_state = np.random.RandomState(3)
  before = random_state.get_state()[1].copy()
  env = _reset(_env())
  assert not env.task.randomization and env.task.randomization.values == {}
  Randomization({}).apply(env.physics, random_state)
  np.testing.assert_array_equal(random_state.get_state()[1], before)
  # The same episodes as the task without the keyword.
  plain = suite.load("grasp", "train", seed=2, task_kwargs=FLOATING)
  empty = _env("train", seed=2)
  for _ in range(2):
    a, b = plain.reset().observation, empty.reset().observation
    for key in a:
      np.testing.assert_array_equal(a[key], b[key])


def test_a_fixed_factor_draws_nothing_so_a_seeded_trial_keeps_its_placement():
  fixed = {"object_mass": [1.5, 1.5], "visible_key_points": [9, 9], "action_latency": [2, 2]}
  plain = suite.load("grasp", "dynamic_8n", seed=4, task_kwargs=dict(
      FLOATING, privileged_observables=True))
  varied = suite.load("grasp", "dynamic_8n", seed=4, task_kwargs=dict(
      FLOATING, privileged_observables=True, randomization=fixed))
  random_state = np.random.RandomState(3)
  before = random_state.get_state()[1].copy()
  assert varied.task.randomization.apply(varied.physics, random_state) == {
      "object_mass": 1.5, "visible_key_points": 9, "action_latency": 2}
  np.testing.assert_array_equal(random_state.get_state()[1], before)
  # A trial seeded alike (as the evaluation seeds each) starts alike, with a
  # heavier cube; later episodes part as the fewer visible points draw less noise.
  for seed in (4, 5):
    plain.random_state.seed(seed)
    varied.random_state.seed(seed)
    a, b = plain.reset().observation, varied.reset().observation
    np.testing.assert_array_equal(a["privileged/object_position"],
                                  b["privileged/object_position"])
    assert varied.physics.bind(varied.task.prop.root_body).mass == pytest.approx(
        1.5 * props.CUBE.mass)


def test_a_composer_distribution_may_stand_for_a_range():
  env = _reset(_env(object_mass=distributions.LogNormal(0.0, 0.3, single_sample=True)))
  assert 0.2 < env.task.randomization.values["object_mass"] < 5.0


@pytest.mark.parametrize("factors, message", [
    ({"mass": [1, 2]}, "unknown randomization factors"),
    ({"object_mass": [2, 1]}, "0 <= low <= high"),
    ({"friction": [0, 1]}, "is a scale"),
    ({"push_force": 1.5}, r"\[low, high\]"),
    ({"visible_key_points": [0, 13]}, "whole numbers"),
    ({"visible_key_points": [4.5, 13]}, "whole numbers"),
    ({"action_latency": [0, 11]}, "whole numbers 0 <= low <= high <= 10"),
    ({"observation_latency": [0.5, 2]}, "whole numbers"),
])
def test_bad_factors_are_refused(factors, message):
  with pytest.raises(ValueError, match=message):
    _env(**factors)


def test_randomised_worlds_match_composer_bit_for_bit():
  kwargs = {"mount": "floating", "lift_probability": 0.5, "train_hold_steps": 20,
            "randomization": {"object_mass": [0.5, 2.0], "friction": [0.5, 1.5],
                              "finger_torque": [0.6, 1.0], "push_force": [0.5, 1.5],
                              "key_point_noise": [0.0, 0.05], "visible_key_points": [4, 13],
                              "action_latency": [0, 3], "observation_latency": [0, 3],
                              "object_size": [0.8, 1.2]}}
  batched = BatchedGraspEnvironment("train", 3, seed=7, task_kwargs=kwargs)
  seen = _drive(SequentialWorlds("train", 3, seed=7, task_kwargs=kwargs), batched,
                steps=480, forward_from=240)
  # Every episode ends by step 470 (400 of grasp, 50 of lift, 20 of hold): new draws after.
  assert seen["terminated"] + seen["truncated"] >= 3
  masses = {env.task.randomization.values["object_mass"] for env in batched.environments}
  assert len(masses) == 3  # each world its own draw
  delays = {(env.task.randomization.values["action_latency"],
             env.task.randomization.values["observation_latency"])
            for env in batched.environments}
  assert delays != {(0, 0)}  # some world was late


def test_a_training_config_sets_them_in_its_task_kwargs():
  from omegaconf import OmegaConf  # pylint: disable=import-outside-toplevel
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  # The recipe's own factors merge with an override's; null clears them first.
  merged = load_config(overrides=["env.task_kwargs.randomization={object_mass: [0.5, 1.5]}"])
  assert set(merged.env.task_kwargs.randomization) == set(FACTORS)
  assert list(merged.env.task_kwargs.randomization.object_mass) == [0.5, 1.5]
  config = load_config(overrides=["env.task_kwargs.randomization=null",
                                  "env.task_kwargs.randomization={object_mass: [0.5, 2.0]}",
                                  "env.task_kwargs.mount=floating"])
  task_kwargs = OmegaConf.to_container(config.env.task_kwargs)
  env = _reset(suite.load("grasp", config.env.task, seed=0, task_kwargs=task_kwargs))
  assert env.task.randomization.factors == ("object_mass",)
  assert 0.5 <= env.task.randomization.values["object_mass"] <= 2.0


def test_the_recipe_draws_every_factor_in_its_final_stage_alone():
  from omegaconf import OmegaConf  # pylint: disable=import-outside-toplevel
  from agents.training.config import DEFAULT_CONFIG, load_config  # pylint: disable=import-outside-toplevel
  from agents.training.curriculum import stages  # pylint: disable=import-outside-toplevel
  config = load_config()
  ranges = OmegaConf.to_container(config.env.task_kwargs.randomization)
  assert set(ranges) == set(FACTORS)
  drawn = {stage.name: OmegaConf.to_container(stage.config.env.task_kwargs)["randomization"]
           for stage in stages(config)}
  assert drawn == {"contact": None, "floating": None, "arm": None, "final": ranges}
  final = OmegaConf.to_container(stages(config)[-1].config.env.task_kwargs)
  env = _reset(suite.load("grasp", config.env.task, seed=0,
                          task_kwargs=dict(final, prop="mustard_bottle")))
  values = env.task.randomization.values
  for name, (low, high) in ranges.items():
    assert low <= values[name] <= high, name
  # The same recipe in the paper's world throughout: no stage draws, the
  # stages and everything else as the recipe's.
  plain = load_config(DEFAULT_CONFIG.with_name("ppo_grasp_unrandomised.yaml"))
  assert all(OmegaConf.to_container(stage.config.env.task_kwargs)["randomization"] is None
             for stage in stages(plain))
  assert [(s.name, s.end) for s in stages(plain)] == [(s.name, s.end) for s in stages(config)]
  plain.env.task_kwargs.randomization = config.env.task_kwargs.randomization
  assert ({key for key in config if plain[key] != config[key]} == {"logging"})
