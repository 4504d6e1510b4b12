"""Many worlds' step state in one call gives each task's own numbers bit for bit."""

import numpy as np
import pytest

from agents.evaluation.scripted import ScriptedGrasper
from graspsuite import suite
from graspsuite.tasks.batch_state import BatchStateReader, GroupedStateReader
from graspsuite.tasks.grasp_world import GraspWorld


def _clear(task):
  task._measured = task._perceived = None  # pylint: disable=protected-access


def _own_state(task, physics):
  """The task's own measurements and view of the current step (fresh caches)."""
  _clear(task)
  measured = task._measurements(physics)[1:]  # pylint: disable=protected-access
  perceived = task._perception_of(physics)[1:]  # pylint: disable=protected-access
  return measured, perceived


@pytest.mark.parametrize("counting, complete_view, props", [
    ("regions", False, ("cube", "cube", "cube")), ("points", True, ("cube", "cube", "cube")),
    ("regions", False, ("cube", "cylinder", "cube"))])
def test_the_reader_gives_each_worlds_own_state_over_scripted_grasps(counting, complete_view,
                                                                      props):
  kwargs = {"test": "lift", "privileged_observables": True, "contact_count": counting}
  if complete_view:
    kwargs.update(noise_std=0.0, partial_view=False)
  envs = [suite.load("grasp", "static", seed=seed, task_kwargs=dict(kwargs, prop=prop))
          for seed, prop in zip((3, 4, 5), props)]
  policy = ScriptedGrasper()
  timesteps = [env.reset() for env in envs]
  tasks, physics = [env.task for env in envs], [env.physics for env in envs]
  reader = BatchStateReader(tasks, physics)
  stable = touching = 0
  for step in range(300):
    timesteps = [env.step(policy(ts.observation)) for env, ts in zip(envs, timesteps)]
    if step == 150:  # world 1's faces go stale: its task must find them anew
      tasks[1].hull_test._facets = np.zeros((0, 3), dtype=np.int64)  # pylint: disable=protected-access
    states = [task._random.get_state() for task in tasks]  # pylint: disable=protected-access
    reference = [_own_state(task, world) for task, world in zip(tasks, physics)]
    if step == 150:
      tasks[1].hull_test._facets = np.zeros((0, 3), dtype=np.int64)  # pylint: disable=protected-access
    for task, state in zip(tasks, states):
      _clear(task)
      task._random.set_state(state)  # pylint: disable=protected-access
    rebuilds = tasks[1].hull_test.rebuilds
    reader.measure()
    observation = reader.perceive()
    if step == 150:  # the reader found the stale world's faces anew, as its task would
      assert tasks[1].hull_test.rebuilds == rebuilds + 1
    for i, (task, world) in enumerate(zip(tasks, physics)):
      measured = task._measurements(world)[1:]  # pylint: disable=protected-access
      perceived = task._perception_of(world)[1:]  # pylint: disable=protected-access
      (points, counts, terms, is_stable), (seen, centre, distances, view) = reference[i]
      np.testing.assert_array_equal(measured[0], points)
      np.testing.assert_array_equal(measured[1], counts)
      np.testing.assert_array_equal(measured[2], terms)
      assert measured[3] == is_stable
      for got, want in zip(perceived, (seen, centre, distances, view)):
        np.testing.assert_array_equal(got, want)
      np.testing.assert_array_equal(observation[i], view)
      stable += is_stable
      touching += counts[0] > 0
  assert stable > 500 and touching > 600  # the scripted hands grasp: contacts and stable grasps


def test_the_reader_refuses_worlds_it_cannot_share():
  a = suite.load("grasp", "static", seed=0)
  b = suite.load("grasp", "static", seed=1, task_kwargs={"contact_count": "points"})
  a.reset(), b.reset()
  with pytest.raises(ValueError, match="differ"):
    BatchStateReader([a.task, b.task], [a.physics, b.physics])
  with pytest.raises(ValueError, match="one physics per task"):
    BatchStateReader([a.task], [a.physics, b.physics])


def test_one_reader_reads_worlds_of_different_objects_each_with_its_own_model():
  # Worlds holding different objects (different compiled models) in one call:
  # the observations in world order and each the world's own (as its task
  # computes it alone).
  props = ["cube", "can", "cube", "wood_block"]
  envs = [suite.load("grasp", "static", seed=seed, task_kwargs={"prop": prop})
          for seed, prop in enumerate(props)]
  twins = [suite.load("grasp", "static", seed=seed, task_kwargs={"prop": prop})
           for seed, prop in enumerate(props)]
  for env in envs + twins:
    env.reset()
  boxes = [env.task.object_box(env.physics)[1] for env in envs]
  assert not np.allclose(boxes[0], boxes[1]) and not np.allclose(boxes[0], boxes[3])
  reader = BatchStateReader([env.task for env in envs], [env.physics for env in envs])
  reader.measure()
  observation = reader.perceive()
  for i, twin in enumerate(twins):
    (points, _, _, _), (_, _, _, view) = _own_state(twin.task, twin.physics)
    np.testing.assert_array_equal(envs[i].task.key_points(envs[i].physics), points)
    np.testing.assert_array_equal(observation[i], view)


def test_the_grouped_reader_groups_worlds_by_their_task_settings():
  settings = [{"prop": "cube"}, {"prop": "can", "contact_count": "points"}, {"prop": "can"},
              {"prop": "cube", "contact_count": "points"}]
  envs = [suite.load("grasp", "static", seed=seed, task_kwargs=kwargs)
          for seed, kwargs in enumerate(settings)]
  twins = [suite.load("grasp", "static", seed=seed, task_kwargs=kwargs)
           for seed, kwargs in enumerate(settings)]
  for env in envs + twins:
    env.reset()
  reader = GroupedStateReader([env.task for env in envs], [env.physics for env in envs])
  assert [group.tolist() for group in reader.groups] == [[0, 2], [1, 3]]
  reader.measure()
  observation = reader.perceive()
  for i, twin in enumerate(twins):
    np.testing.assert_array_equal(observation[i], _own_state(twin.task, twin.physics)[1][3])
  with pytest.raises(ValueError, match="one physics per task"):
    GroupedStateReader([envs[0].task], [])


def test_the_reader_gives_each_arms_own_safety_flags():
  # Three arm worlds in one call: one free, one with a joint 5 mrad inside its
  # limit, one folded onto itself; the reader's flags are each task's own and
  # end the episode as the task's own check does.
  envs = [suite.load("grasp", "static", seed=seed, task_kwargs={"mount": "arm"})
          for seed in range(3)]
  for env in envs:
    env.reset()
  tasks, physics = [env.task for env in envs], [env.physics for env in envs]
  high = tasks[1].mount.joint_limits[6, 1]
  physics[1].bind(tasks[1].mount.joints[6]).qpos = high - 0.005  # the flange's turn
  physics[2].bind(tasks[2].mount.joints).qpos = [-1.97, 1.66, 0.09, -2.72, 0.72, 2.91, 0.65]
  for world in physics:
    world.forward()
  reader = BatchStateReader(tasks, physics)
  measured = reader.measure()
  want = [(False, False), (True, False), (False, True)]
  assert measured.safety.tolist() == [list(flags) for flags in want]
  for task, world, flags in zip(tasks, physics, want):
    assert GraspWorld.robot_safety(task, world) == flags  # computed anew
    assert task._safety[1] == flags  # pylint: disable=protected-access
    assert task.robot_safety(world) == flags  # as stored
    task.after_step(world, None)
  assert [task.episode_metrics["terminated_by"] for task in tasks] == [
      None, "joint_limit", "self_collision"]
