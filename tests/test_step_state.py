"""The task's two compiled per-step calls give the per-piece functions' numbers bit for bit."""

import math

import numpy as np
import pytest

from agents.scripted import ScriptedGrasper
from graspsuite import suite
from graspsuite.tasks import grasp, perception, rewards
from graspsuite.tasks.contacts import count_contacts, count_touching_geoms
from graspsuite.tasks.step_state import measure_state


def _reference_measurements(task, physics, counting):
  """Key points, (n_con, n_c), the six terms and the stable-grasp flag, piece by piece."""
  index, data = task._indices(physics), physics.data  # pylint: disable=protected-access
  prop, inner, outer, _ = task._geom_masks(physics)  # pylint: disable=protected-access
  body = index["prop_body"]
  points = task.prop.key_points_at(data.xpos[body], data.xmat[body])
  count = count_touching_geoms if counting == "regions" else count_contacts
  n_con, n_c = count(physics, prop, inner), count(physics, prop, outer)
  terms = rewards.reward_terms(
      data.site_xpos[index["grasp_sites"]],
      data.site_xmat[index["grasp_sites"]].reshape(-1, 3, 3)[:, :, 2],
      data.site_xpos[index["hull_sites"]], points, data.site_xpos[index["centre_site"]],
      n_con, n_c, data.sensordata[index["velocity"]])
  pads = data.sensordata[index["inner_sensors"]].tolist()
  vx, vy, vz = data.sensordata[index["velocity"]].tolist()
  stable = bool(n_con > 0 and pads[5] + pads[6] > 0 and pads[1] + pads[2] + pads[3] + pads[4] > 0
                and math.sqrt(vx * vx + vy * vy + vz * vz) < grasp.STABLE_SPEED)
  return points, np.array([n_con, n_c], dtype=float), terms, stable


def _reference_view(task, physics, key_points, random_state):
  """The observed key points, X_r and d from perception's functions."""
  index, data = task._indices(physics), physics.data  # pylint: disable=protected-access
  palm = data.site_xpos[index["palm_site"]]
  observed, _ = perception.observe_key_points(key_points, palm, task.perception, random_state)
  yaw = float(task.hand.palm_yaw(physics)[0])
  return (observed, perception.centre_in_hand_frame(observed, palm, yaw),
          rewards.nearest_distances(data.site_xpos[index["tip_sites"]], observed))


@pytest.mark.parametrize("counting, complete_view", [("regions", False), ("points", True)])
def test_compiled_step_state_equals_the_functions_over_a_scripted_grasp(counting, complete_view):
  kwargs = {"test": "lift", "privileged_observables": True, "contact_count": counting}
  if complete_view:
    kwargs.update(noise_std=0.0, partial_view=False)
  env = suite.load("grasp", "static", seed=3, task_kwargs=kwargs)
  policy = ScriptedGrasper()
  timestep = env.reset()
  task, physics = env.task, env.physics
  stable_steps = touching_steps = inside_steps = 0
  for step in range(460):  # the grasp and the lift
    # The step's one random draw is the view's noise, taken when composer reads
    # the observation at the step's end: a copy of the state before it draws the same.
    before = np.random.RandomState()
    before.set_state(task._random.get_state())  # pylint: disable=protected-access
    timestep = env.step(policy(timestep.observation))
    if step % 5:
      continue
    points, counts, terms, stable = _reference_measurements(task, physics, counting)
    state = task._measurements(physics)  # pylint: disable=protected-access
    np.testing.assert_array_equal(state[1], points)
    np.testing.assert_array_equal(state[2], counts)
    np.testing.assert_array_equal(state[3], terms)
    assert state[4] == stable
    view = task._perception_of(physics)  # pylint: disable=protected-access
    for got, want in zip(view[1:4], _reference_view(task, physics, points, before)):
      np.testing.assert_array_equal(got, want)
    stable_steps += stable
    touching_steps += counts[0] > 0
    inside_steps += terms[3] > 0
  # The states covered contact, key points inside the hand's hull and stable grasps.
  assert stable_steps > 10 and touching_steps > 20 and inside_steps > 20, (
      stable_steps, touching_steps, inside_steps)


def test_policy_observation_is_composers_observation():
  env = suite.load("grasp", "train", seed=5, task_kwargs={"mount": "floating"})
  timestep = env.reset()
  rng = np.random.default_rng(0)
  for _ in range(30):
    timestep = env.step(rng.uniform(-1, 1, size=6))
    np.testing.assert_array_equal(env.task.policy_observation(env.physics),
                                  grasp.flat_policy_observation(timestep.observation))


def test_stable_grasp_needs_f3_and_f1_or_f2_pressing_and_a_slow_object():
  env = suite.load("grasp", "static", seed=3, task_kwargs={"privileged_observables": True})
  policy = ScriptedGrasper()
  timestep = env.reset()
  task, physics = env.task, env.physics
  while not task.stable_grasp_now:
    timestep = env.step(policy(timestep.observation))
  inputs = task._measurement_inputs(physics)  # pylint: disable=protected-access
  pads = task._indices(physics)["inner_sensors"]  # pylint: disable=protected-access
  velocity = task._indices(physics)["velocity"]  # pylint: disable=protected-access

  def stable(pressing=None, speed=None):
    sensordata = inputs[4].copy()
    if pressing is not None:  # only these inner pads (palm 0, F1 1-2, F2 3-4, F3 5-6) press
      sensordata[pads] = [1.0 if pad in pressing else 0.0 for pad in range(7)]
    if speed is not None:
      sensordata[velocity] = [speed, 0.0, 0.0]
    hull = rewards.ConvexHullTest()
    out = (np.empty((27, 3)), np.empty(2), np.empty(6))
    return measure_state(*inputs[:4], sensordata, *inputs[5:], hull.facets, True, hull.tolerance,
                         grasp.STABLE_SPEED, *out)[1]

  assert stable()
  assert stable(pressing={5, 1}) and stable(pressing={6, 4})
  assert not stable(pressing={1, 2, 3, 4})  # no F3 pad
  assert not stable(pressing={0, 5, 6})  # F3 and the palm only
  assert not stable(speed=grasp.STABLE_SPEED) and stable(speed=0.9 * grasp.STABLE_SPEED)
