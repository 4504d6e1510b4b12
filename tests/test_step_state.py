"""The task's two compiled per-step calls give the per-piece functions' numbers bit for bit."""

import math

import numpy as np
import pytest

from agents.evaluation.scripted import ScriptedGrasper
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
  velocity = data.sensordata[index["velocity"]]
  if task.stable_speed_frame == "hand":  # against the hand's motion at the object's centre
    linear, angular = (data.sensordata[a:a + 3] for a in index["palm_velocity"])
    lever = data.site_xpos[index["centre_site"]] - data.site_xpos[index["palm_site"]]
    velocity = velocity - (linear + np.cross(angular, lever))
  vx, vy, vz = velocity.tolist()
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


@pytest.mark.parametrize("counting, complete_view, frame",
                         [("regions", False, "hand"), ("points", True, "world")])
def test_compiled_step_state_equals_the_functions_over_a_scripted_grasp(counting, complete_view,
                                                                         frame):
  kwargs = {"test": "lift", "privileged_observables": True, "contact_count": counting,
            "stable_speed_frame": frame}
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


def _stable_grasp_probe():
  """A scripted static grasp run until the test first finds it stable, and a
  function that reruns the test on that state with pads, the object's
  velocity and the palm's motion replaced."""
  env = suite.load("grasp", "static", seed=3, task_kwargs={"privileged_observables": True})
  policy = ScriptedGrasper()
  timestep = env.reset()
  task, physics = env.task, env.physics
  while not task.stable_grasp_now:
    timestep = env.step(policy(timestep.observation))
  inputs = task._measurement_inputs(physics)  # pylint: disable=protected-access
  index = task._indices(physics)  # pylint: disable=protected-access
  in_hand = 15  # measure_state's speed_in_hand
  assert inputs[in_hand] is True and inputs[in_hand - 1] is index["palm_velocity"]
  linear, angular = index["palm_velocity"]
  lever = (physics.data.site_xpos[index["centre_site"]]
           - physics.data.site_xpos[index["palm_site"]])

  def stable(pressing=None, velocity=None, palm=(0.0, 0.0, 0.0), spin=(0.0, 0.0, 0.0),
             frame="hand"):
    sensordata = inputs[4].copy()
    if pressing is not None:  # only these inner pads (palm 0, F1 1-2, F2 3-4, F3 5-6) press
      sensordata[index["inner_sensors"]] = [1.0 if pad in pressing else 0.0 for pad in range(7)]
    if velocity is not None:
      sensordata[index["velocity"]] = velocity
      sensordata[linear:linear + 3] = palm
      sensordata[angular:angular + 3] = spin
    arguments = list(inputs)
    arguments[4], arguments[in_hand] = sensordata, frame == "hand"
    hull = rewards.ConvexHullTest()
    out = (np.empty((27, 3)), np.empty(2), np.empty(6))
    return measure_state(*arguments, hull.facets, True, hull.tolerance, grasp.STABLE_SPEED,
                         *out)[1]

  return stable, lever


def test_stable_grasp_needs_f3_and_f1_or_f2_pressing_and_a_slow_object():
  stable, _ = _stable_grasp_probe()
  assert stable()
  assert stable(pressing={5, 1}) and stable(pressing={6, 4})
  assert not stable(pressing={1, 2, 3, 4})  # no F3 pad
  assert not stable(pressing={0, 5, 6})  # F3 and the palm only
  limit = grasp.STABLE_SPEED
  for frame in grasp.STABLE_SPEED_FRAMES:
    assert not stable(velocity=(limit, 0.0, 0.0), frame=frame)
    assert stable(velocity=(0.9 * limit, 0.0, 0.0), frame=frame)


def test_a_carried_object_is_held_against_the_hand_and_moving_in_the_world():
  stable, lever = _stable_grasp_probe()
  assert 0.02 < np.linalg.norm(lever) < 0.1  # the cube's centre a few cm from the palm
  # A fast turn (3 rad/s), so that the lever term alone exceeds the limit.
  palm, spin = np.array([0.15, -0.05, 0.0]), np.array([0.0, 0.0, 3.0])
  turning = np.cross(spin, lever)
  assert np.linalg.norm(turning) > grasp.STABLE_SPEED
  carried = palm + turning  # the cube moving with the hand
  assert np.linalg.norm(carried) > 1.5 * grasp.STABLE_SPEED
  assert stable(velocity=carried, palm=palm, spin=spin, frame="hand")
  assert not stable(velocity=carried, palm=palm, spin=spin, frame="world")
  # The same cube velocity with a hand that does not turn: slipping.
  assert not stable(velocity=carried, palm=palm, frame="hand")
  # The cube at rest in the world while the hand moves on: slipping in the hand.
  assert not stable(velocity=(0.0, 0.0, 0.0), palm=palm, spin=spin, frame="hand")
  assert stable(velocity=(0.0, 0.0, 0.0), palm=palm, spin=spin, frame="world")


def test_a_cube_lifted_in_the_hand_rests_against_it_until_it_slips():
  # The robot raises the hand at up to 0.2 m/s: over the stable-grasp speed in the world.
  env = suite.load("grasp", "static", seed=3,
                   task_kwargs={"test": "lift", "privileged_observables": True})
  policy = ScriptedGrasper()
  timestep = env.reset()
  task, physics = env.task, env.physics
  index = task._indices(physics)  # pylint: disable=protected-access
  world_speeds, held = [], []
  while task.phase != "hold":
    timestep = env.step(policy(timestep.observation))
    if task.phase == "lift":
      world_speeds.append(np.linalg.norm(physics.data.sensordata[index["velocity"]]))
      held.append(task._measurements(physics)[4])  # pylint: disable=protected-access
  assert len(held) == grasp.LIFT_STEPS
  # Steps 5-17 of the lift: moving at 0.17-0.2 m/s in the world, at rest in the hand.
  assert min(world_speeds[5:18]) > 1.5 * grasp.STABLE_SPEED and all(held[5:18])
  # Later in this lift the cube shifts from F1's pads onto F2's (0.33 m/s against
  # the hand for a step): a slip, which the test still finds.
  assert not all(held[21:])
