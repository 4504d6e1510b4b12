"""The step state of many grasp worlds in one compiled call per half.

A world's task reads its state twice a control step: after the physics its
measurements (:func:`~graspsuite.tasks.step_state.measure_state`: key points,
contact counts, reward terms, the stable-grasp flag; on the arm also
:func:`~graspsuite.tasks.robot_safety.safety_flags`) and, after its own
after-step logic, the policy's noisy view
(:func:`~graspsuite.tasks.step_state.perceive`). World by world each is a
compiled call on some twenty-five arguments, and handing them over costs more
than the arithmetic. :class:`BatchStateReader` makes one call for all worlds,
whatever object each holds: it holds each world's ``mjData`` arrays (views
that stay valid while the data lives) and its compiled model's ids and
masks, gathers the step's contacts, runs the same two kernels world by world
inside one compiled loop, and gives each task its
results (:meth:`GraspTask.store_measurements`,
:meth:`GraspTask.store_perception`), where the task's own code then finds
them. Same kernels, same inputs, same random draws in the same order per
world: the numbers are those of the tasks' own calls bit for bit
(``tests/test_batch_state.py``, ``tests/test_batched.py``). A world whose hand
hull's faces went stale this step has them found anew inside the call, as
its task would.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numba import typed

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.geometry import NUM_KEY_POINTS
from graspsuite.tasks.grasp import POLICY_OBSERVATION_SIZE, STABLE_SPEED
from graspsuite.tasks.rewards import TERM_NAMES, supporting_facets
from graspsuite.tasks.robot_safety import safety_flags
from graspsuite.tasks.step_state import measure_state, perceive


@numba.njit(cache=True)
def _measure_worlds(site_xpos, site_xmat, xpos, xmat, sensordata, qpos, geom1, geom2,
                    contact_start, grasp_sites, hull_sites, centre_site, prop_body, inner_adr,
                    velocity_adr, palm_site, palm_velocity_adr, speed_in_hand, prop_mask,
                    inner_mask, outer_mask, count_regions, bbox_offset, half_extents, facets,
                    tolerance, stable_speed, check_safety, qpos_adr, lower,
                    upper, robot_mask, key_points, counts, terms, rebuilt, stable, safety, centre):
  """:func:`measure_state` of every world ``i``: its arrays, its model's ids
  and masks (the lists' and id arrays' entry ``i``: worlds of different
  objects have different compiled models), its contacts
  ``contact_start[i]:contact_start[i + 1]`` of ``geom1``/``geom2``, its
  object's box ``bbox_offset[i]``, ``half_extents[i]``; where
  ``check_safety`` its :func:`safety_flags`; and its object's centre.
  Where a world's hull ``facets`` went stale, finds them anew from its hull
  sites (:func:`supporting_facets`, as its task's
  :class:`~graspsuite.tasks.rewards.ConvexHullTest` would), stores them at
  ``facets[i]``, sets ``rebuilt[i]`` and measures with them."""
  for i in range(len(site_xpos)):
    start, end = contact_start[i], contact_start[i + 1]
    sites = hull_sites[i]
    for axis in range(3):
      centre[i, axis] = site_xpos[i][centre_site[i], axis]
    for fresh in (False, True):
      done, stable[i] = measure_state(
          site_xpos[i], site_xmat[i], xpos[i], xmat[i], sensordata[i], geom1[start:end],
          geom2[start:end], grasp_sites[i], sites, centre_site[i], prop_body[i], inner_adr[i],
          velocity_adr[i], palm_site[i], palm_velocity_adr[i], speed_in_hand, prop_mask[i],
          inner_mask[i], outer_mask[i], count_regions, bbox_offset[i], half_extents[i],
          facets[i], fresh, tolerance, stable_speed, key_points[i], counts[i], terms[i])
      rebuilt[i] = fresh
      if done or fresh:  # with fresh faces the result stands (stale ones: a flat hull)
        break
      hull = np.empty((sites.shape[0], 3))
      for k in range(sites.shape[0]):
        for axis in range(3):
          hull[k, axis] = site_xpos[i][sites[k], axis]
      facets[i] = supporting_facets(hull, tolerance)
    if check_safety:
      safety[i, 0], safety[i, 1] = safety_flags(qpos[i], geom1[start:end], geom2[start:end],
                                                qpos_adr[i], lower, upper, robot_mask[i])


@numba.njit(cache=True)
def _perceive_worlds(key_points, site_xpos, site_xmat, palm_site, tip_sites, noise, noisy,
                     partial, num_visible, qpos, finger_adr, sensordata, inner_adr, observed,
                     centre, distances, state):
  """:func:`perceive` of every world ``i``, from its key points, its model's
  ids (entry ``i`` of ``palm_site``, ``tip_sites``, ``finger_adr``,
  ``inner_adr``), the number of points in its view ``k = num_visible[i]``
  (all of them unless ``partial``) and its noise draw ``noise[i, :k]`` where
  ``noisy[i]``; its observed points go to ``observed[i, :k]``."""
  for i in range(len(site_xpos)):
    positions = site_xpos[i]
    sites = tip_sites[i]
    tips = np.empty((sites.shape[0], 3))
    for k in range(sites.shape[0]):
      for axis in range(3):
        tips[k, axis] = positions[sites[k], axis]
    count = num_visible[i]
    seen, c, d, s = perceive(key_points[i], positions[palm_site[i]], site_xmat[i][palm_site[i]],
                             tips, noise[i, :count], noisy[i], partial, count, qpos[i],
                             finger_adr[i], sensordata[i], inner_adr[i])
    observed[i, :count] = seen
    centre[i] = c
    distances[i] = d
    state[i] = s


def _readable_together(task_a, task_b):
  """True if one :class:`BatchStateReader` call can read both tasks' worlds:
  the same task settings (their models, and so their objects, may differ)."""
  return (task_b.perception == task_a.perception
          and task_b.contact_count == task_a.contact_count
          and task_b.stable_speed_frame == task_a.stable_speed_frame
          and task_b.mount_kind == task_a.mount_kind
          and np.array_equal(task_b.stop_limits, task_a.stop_limits)
          and task_b.hull_test.tolerance == task_a.hull_test.tolerance)


def _per_world(values, dtype):
  """A typed list of each world's array (compiled code indexes it by world)."""
  return typed.List([np.ascontiguousarray(v, dtype=dtype) for v in values])


class WorldMeasurements(NamedTuple):
  """What the episode bookkeeping reads of every world's step (row ``i``:
  world ``i``).

  Attributes:
    terms: (N, 6) the unweighted reward terms.
    stable: (N,) the stable-grasp test.
    safety: (N, 2) an arm joint within its limit margin, two robot parts
      touching (False on a floating mount).
    centre: (N, 3) the object's centre.
    key_points: (N, 27, 3) the object's key points.
  """
  terms: np.ndarray
  stable: np.ndarray
  safety: np.ndarray
  centre: np.ndarray
  key_points: np.ndarray


class BatchStateReader:
  """Measures and perceives many worlds at once, in one compiled call a half.

  The worlds may hold different objects (different compiled models): each
  world's ids, sensor addresses and geom masks are its own model's.

  Args:
    tasks: one :class:`~graspsuite.tasks.grasp.GraspTask` per world, all with
      the same perception settings, contact counting, stable-grasp frame and
      mount.
    physics: each world's ``dm_control`` physics (its data must outlive the
      reader; build a new one when a world's data is replaced).
  """

  def __init__(self, tasks, physics):
    tasks, physics = list(tasks), list(physics)
    if not tasks or len(tasks) != len(physics):
      raise ValueError(f"need one physics per task and at least one world, got {len(tasks)} "
                       f"tasks and {len(physics)} physics")
    for task in tasks[1:]:
      if not _readable_together(tasks[0], task):
        raise ValueError("the worlds differ in their perception, contact counting, "
                         "stable-grasp frame or mount: read each world's state through its own "
                         "task, or group them (GroupedStateReader)")
    self._tasks, self._physics = tasks, physics
    self._datas = [world.data.ptr for world in physics]
    indices = [task.step_state_layout(world)[0] for task, world in zip(tasks, physics)]
    constants = [task.measurement_constants(world) for task, world in zip(tasks, physics)]
    # measurement_constants' order: grasp sites, hull sites, centre site, prop
    # body, inner sensors, velocity address, palm site, palm velocity, speed in
    # the hand (a setting), prop, inner and outer masks, region counting (a setting).
    columns = list(zip(*constants))
    self._measured_ids = (
        _per_world(columns[0], np.int64), _per_world(columns[1], np.int64),
        np.array(columns[2], dtype=np.int64), np.array(columns[3], dtype=np.int64),
        _per_world(columns[4], np.int64), np.array(columns[5], dtype=np.int64),
        np.array(columns[6], dtype=np.int64), _per_world(columns[7], np.int64),
        bool(columns[8][0]), _per_world(columns[9], np.bool_), _per_world(columns[10], np.bool_),
        _per_world(columns[11], np.bool_), bool(columns[12][0]))
    # Each world's object box: its prop's, times the world's object_scale of
    # the episode (graspsuite.tasks.randomization).
    self._box = tuple(np.array([index[key] for index in indices], dtype=float)
                      for key in ("bbox_offset", "half_extents"))
    self._resized = any("object_size" in task.randomization.factors for task in tasks)
    # The robot's safety checks, in the same call (the arm's; a floating
    # mount's yaw stop; a free floating hand has none).
    self._check_safety = tasks[0].checks_robot_safety
    safety = [task.safety_constants(world) for task, world in zip(tasks, physics)]
    self._safety_constants = (_per_world([c[0] for c in safety], np.int64), safety[0][1],
                              safety[0][2], _per_world([c[3] for c in safety], np.bool_))
    self._perceived_ids = (np.array([index["palm_site"] for index in indices], dtype=np.int64),
                           _per_world([index["tip_sites"] for index in indices], np.int64),
                           _per_world([index["finger_qpos"] for index in indices], np.int64),
                           _per_world([index["inner_sensors"] for index in indices], np.int64))
    self._partial = tasks[0].perception.partial_view
    self._site_xpos = typed.List([d.site_xpos for d in self._datas])
    self._site_xmat = typed.List([d.site_xmat for d in self._datas])
    self._xpos = typed.List([d.xpos for d in self._datas])
    self._xmat = typed.List([d.xmat for d in self._datas])
    self._sensordata = typed.List([d.sensordata for d in self._datas])
    self._qpos = typed.List([d.qpos for d in self._datas])
    hulls = [task.hull_test for task in tasks]
    self._hulls = hulls
    self._facets_seen = [hull.facets for hull in hulls]
    self._facets = typed.List(self._facets_seen)
    self._facets[0] = self._facets_seen[0]  # compiles the list's item setter now, not mid-run
    self._tolerance = hulls[0].tolerance
    self._contact_start = np.zeros(len(tasks) + 1, dtype=np.int64)

  @property
  def num_worlds(self):
    return len(self._tasks)

  def measure(self):
    """Every world's measurements of its current physics state, stored in its
    task; returns them as a :class:`WorldMeasurements` of all worlds."""
    n = len(self._tasks)
    geoms = []
    start = self._contact_start
    for i, data in enumerate(self._datas):
      geoms.append(data.contact.geom)
      start[i + 1] = start[i] + data.ncon
    for i, hull in enumerate(self._hulls):
      if hull.facets is not self._facets_seen[i]:  # the task found new faces
        self._facets_seen[i] = hull.facets
        self._facets[i] = hull.facets
    contacts = np.concatenate(geoms)  # (geom1, geom2) of each contact, world after world
    key_points = np.empty((n, NUM_KEY_POINTS, 3))
    counts, terms = np.empty((n, 2)), np.empty((n, len(TERM_NAMES)))
    rebuilt, stable = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    safety = np.zeros((n, 2), dtype=np.bool_)
    centre = np.empty((n, 3))
    box = self._box
    if self._resized:  # each world's scale of this episode
      scales = np.array([task.object_scale for task in self._tasks])
      box = tuple(part * scales[:, None] for part in box)
    _measure_worlds(self._site_xpos, self._site_xmat, self._xpos, self._xmat, self._sensordata,
                    self._qpos, np.ascontiguousarray(contacts[:, 0]),
                    np.ascontiguousarray(contacts[:, 1]), start, *self._measured_ids,
                    *box, self._facets, self._tolerance, STABLE_SPEED, self._check_safety,
                    *self._safety_constants, key_points, counts, terms, rebuilt, stable, safety,
                    centre)
    for i, (task, world) in enumerate(zip(self._tasks, self._physics)):
      if rebuilt[i]:  # its hull's faces went stale and the call found them anew
        self._facets_seen[i] = self._facets[i]
        self._hulls[i].adopt(self._facets_seen[i])
      task.store_measurements(world, key_points[i], counts[i], terms[i], stable[i],
                              safety[i] if self._check_safety else None)
    return WorldMeasurements(terms, stable, safety, centre, key_points)

  def perceive(self, key_points=None):
    """Every world's view of its current state, stored in its task; returns
    the policy observations, (N, 17). ``key_points``: the worlds' key points
    of this state where the caller has them (:meth:`measure`'s), else each
    task's."""
    n = len(self._tasks)
    if key_points is None:
      key_points = np.empty((n, NUM_KEY_POINTS, 3))
      for i, (task, world) in enumerate(zip(self._tasks, self._physics)):
        key_points[i] = task.key_points(world)
    # Each world's own count of visible points and noise (both may be drawn
    # per episode: graspsuite.tasks.randomization).
    views = np.array([task.episode_perception.num_visible if self._partial else NUM_KEY_POINTS
                      for task in self._tasks], dtype=np.int64)
    noise = np.zeros((n, NUM_KEY_POINTS, 3))
    noisy = np.zeros(n, dtype=np.bool_)
    for i, task in enumerate(self._tasks):
      draw, noisy[i] = task.draw_perception_noise()
      if noisy[i]:
        noise[i, :views[i]] = draw
    observed = np.empty((n, NUM_KEY_POINTS, 3))
    palm_site, tip_sites, finger_adr, inner_adr = self._perceived_ids
    centre, distances = np.empty((n, 3)), np.empty((n, len(tip_sites[0])))
    state = np.empty((n, POLICY_OBSERVATION_SIZE))
    _perceive_worlds(key_points, self._site_xpos, self._site_xmat, palm_site, tip_sites, noise,
                     noisy, self._partial, views, self._qpos, finger_adr, self._sensordata,
                     inner_adr, observed, centre, distances, state)
    for i, (task, world) in enumerate(zip(self._tasks, self._physics)):
      task.store_perception(world, observed[i, :views[i]], centre[i], distances[i], state[i])
    return state.copy()


class GroupedStateReader:
  """A :class:`BatchStateReader` per group of worlds that one call can read
  together (the same task settings: their objects may differ), for worlds
  whose tasks differ in those settings; one group is exactly a
  :class:`BatchStateReader`.

  Args:
    tasks, physics: as :class:`BatchStateReader`.
  """

  def __init__(self, tasks, physics):
    tasks, physics = list(tasks), list(physics)
    if not tasks or len(tasks) != len(physics):
      raise ValueError(f"need one physics per task and at least one world, got {len(tasks)} "
                       f"tasks and {len(physics)} physics")
    groups = []  # [(first world, [worlds])]
    for i, task in enumerate(tasks):
      for first, members in groups:
        if _readable_together(tasks[first], task):
          members.append(i)
          break
      else:
        groups.append((i, [i]))
    self._groups = [np.array(members, dtype=np.int64) for _, members in groups]
    self._readers = [BatchStateReader([tasks[i] for i in members], [physics[i] for i in members])
                     for members in self._groups]
    self._num_worlds = len(tasks)

  @property
  def num_worlds(self):
    return self._num_worlds

  @property
  def groups(self):
    """The worlds of each group, in order of their first world."""
    return tuple(members.copy() for members in self._groups)

  def measure(self):
    """:meth:`BatchStateReader.measure` of every group; the
    :class:`WorldMeasurements` of all worlds in world order."""
    if len(self._readers) == 1:
      return self._readers[0].measure()
    n = self._num_worlds
    out = WorldMeasurements(np.empty((n, len(TERM_NAMES))), np.empty(n, dtype=np.bool_),
                            np.zeros((n, 2), dtype=np.bool_), np.empty((n, 3)),
                            np.empty((n, NUM_KEY_POINTS, 3)))
    for members, reader in zip(self._groups, self._readers):
      for mine, theirs in zip(out, reader.measure()):
        mine[members] = theirs
    return out

  def perceive(self, key_points=None):
    """:meth:`BatchStateReader.perceive` of every group; the policy
    observations of all worlds in world order, (N, 17)."""
    if len(self._readers) == 1:
      return self._readers[0].perceive(key_points)
    state = np.empty((self._num_worlds, POLICY_OBSERVATION_SIZE))
    for members, reader in zip(self._groups, self._readers):
      state[members] = reader.perceive(None if key_points is None else key_points[members])
    return state
