"""The grasping task: the paper's state, reward, episodes, disturbances and tests.

One :class:`GraspTask` class serves every scenario of
:mod:`graspsuite.tasks.scenarios`. An episode is a grasp phase of exactly 400
control steps (8 s) and, when a test is chosen, the test phases after it:

* lift: the task raises the hand 0.2 m in 1 s, then holds it there for
  10 s; success if the object stays up all along. The robot moves the hand
  in the test phases (the paper: "the robot first lifts up the hand"); the
  policy stays in the loop for the fingers. ``test_hand_motion="policy"``
  lets the policy's planar hand velocities act in the test phases too.
* shake 12 N / 15 N: the lift, then 10 s with a 0.3 s push of 12 N (15 N) on
  the object's centre at the start of every second, in a random direction.
* lift_and_shake: lift hold, 12 N shake and 15 N shake, one after the other.

"Held" means the object's centre stays at least 0.1 m (half the lift) above
where it stood. A failed test ends the episode. Episodes end early, with
discount 0, when an arm joint reaches its limit, the arm collides with
itself, or the object leaves the workspace, and when the physics becomes
unstable (``terminated_by="physics"``); the time limit is a truncation
(discount 1).
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np
from dm_control.composer.observation import observable

from graspsuite.entities.props import PrimitiveProp
from graspsuite.geometry import NUM_KEY_POINTS
from graspsuite.per_model import PerModel
from graspsuite.tasks import episode_state, initial_states, rewards, scenarios
from graspsuite.tasks.contacts import count_contacts, geom_mask
from graspsuite.tasks.episode_state import (FAILURE, FAILURE_EVENT_TIME, FAILURE_NAMES,
                                            PHASE_INDEX, PHYSICS, RECOVERY_TIME,
                                            RESULT_NAMES, STABLE_GRASP_TIME, STABLE_SINCE, STEP,
                                            EpisodeState, advance_episodes, push_force,
                                            weighted_reward)
from graspsuite.tasks.grasp_world import ACTION_MINIMUM, GraspWorld
from graspsuite.tasks.latency import DelayLine
from graspsuite.tasks.perception import PerceptionSettings, draw_noise
from graspsuite.tasks.randomization import Randomization
from graspsuite.tasks.step_state import measure_state, perceive

GRASP_STEPS = 400  # 8 s at 50 Hz (paper: 400 time steps per learning path)
LIFT_HEIGHT = 0.2  # m
LIFT_SPEED = 0.2  # m/s
LIFT_STEPS = int(round(LIFT_HEIGHT / LIFT_SPEED * 50))  # 50 steps = 1 s
HOLD_STEPS = 500  # 10 s (paper)
HELD_HEIGHT = 0.5 * LIFT_HEIGHT  # m above the resting height while held
# Training: probability of the normal initial state (the paper's beta; not
# given there). 0.8 leaves one episode in ten to each special state.
DEFAULT_BETA = 0.8
# Training: the share of the special starts (1 - beta) that is the
# close-finger state, the rest the shallow one; 0.5: the paper's two states
# alike (drawn by random_state.choice of the two, as before the setting).
DEFAULT_CLOSE_FINGER_SHARE = 0.5
# Who moves the hand in the plane during the test phases (lift, hold, shake):
# "robot" (the default) holds its planar position and yaw while it lifts, the
# policy driving the fingers; "policy" keeps the policy's v_x, v_y and yaw
# rate acting. The policy's state has no hand position in the workspace, so
# under "policy" a small constant velocity bias walks a held object out of
# the workspace over the 30 s of lift and shake tests (docs/log.md).
TEST_HAND_MOTIONS = ("robot", "policy")
# How r_contact (n_con) and p_collision (n_c) count contacts with the object.
# "regions": the hand's sensing regions that touch it, at most 7 inner (palm
# pad, six finger pads) and 10 outer (hand base, three knuckles, six link
# backs): the paper's "virtual sites for detecting contact". "points":
# MuJoCo contact points (a flat pad on a cube face makes up to four), the
# literal reading, kept for the ablation (docs/tasks.md).
CONTACT_COUNTS = ("regions", "points")
# Training only: the share of episodes that go on after the grasp phase into
# the lift (1 s) and a short hold, so that the policy experiences the lift it
# is evaluated on. The paper's learning path is the 400-step grasp phase alone
# (lift_probability 0, the default); docs/log.md says why and measures.
TRAIN_HOLD_STEPS = 100  # default: 2 s of hold after the 1 s lift
# A stable grasp, for the recovery time: pads of F3 and of F1 or F2 touch the
# object (opposition) and the object moves slower than this.
STABLE_SPEED = 0.1  # m/s
# Against what the stable-grasp test measures the object's speed: "hand" (the
# default), the hand's own motion at the object's centre, so that a cube
# carried in a firm grasp counts as held; "world", its speed in the world,
# which counts carrying as slipping (docs/tasks.md measures the difference).
STABLE_SPEED_FRAMES = ("hand", "world")
# Control steps in a row that the stable-grasp test may fail without ending
# the stable grasp: 2 (40 ms). The paper's recovery ends at "a robust grasp
# which passes the lift-and-shake tests"; a grasp whose test fails for a step
# or two (a pad losing contact, the object shifting a few mm against the
# hand) and that then passes them is that grasp, not a new one; opening and
# closing the fingers takes far longer (docs/tasks.md measures 0 against 2).
# 0: the first failed step ends it.
STABLE_BREAK_STEPS = 2
# The object may not leave this box (beyond it the arm cannot follow).
OBJECT_BOUNDS_X = (0.25, 0.90)
OBJECT_BOUNDS_Y = (-0.45, 0.45)
OBJECT_BOUNDS = np.array(OBJECT_BOUNDS_X + OBJECT_BOUNDS_Y)  # as advance_episodes reads them

# The paper's state S = {X_r, theta, q, d, F}: the policy observables, in
# order, with their sizes (17 values in all).
POLICY_OBSERVATION_LAYOUT = (("object_position", 3), ("hand_yaw", 1), ("finger_angles", 3),
                             ("fingertip_distances", 3), ("contact_forces", 7))
POLICY_OBSERVATION_KEYS = tuple(key for key, _ in POLICY_OBSERVATION_LAYOUT)
POLICY_OBSERVATION_SIZE = sum(size for _, size in POLICY_OBSERVATION_LAYOUT)


def flat_policy_observation(observation):
  """The policy observables of a composer observation (a mapping by key), as
  one (17,) vector in :data:`POLICY_OBSERVATION_LAYOUT` order."""
  return np.concatenate([np.ravel(observation[key]) for key in POLICY_OBSERVATION_KEYS])

_PLANAR = slice(0, 3)  # v_x, v_y, yaw rate in the action
_LATERAL_DIRECTIONS = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])


def _any_horizontal_direction(random_state):
  """A horizontal unit vector at an angle drawn uniformly all round (one draw)."""
  angle = random_state.uniform(-np.pi, np.pi)
  return np.array([np.cos(angle), np.sin(angle), 0.0])


def _test_phases(test):
  """[(phase name, steps, shake force)] after the grasp phase."""
  lift = [("lift", LIFT_STEPS, 0.0)]
  if test == scenarios.TEST_NONE:
    return []
  if test == scenarios.TEST_LIFT:
    return lift + [("hold", HOLD_STEPS, 0.0)]
  if test == scenarios.TEST_SHAKE_12:
    return lift + [("shake_12", HOLD_STEPS, 12.0)]
  if test == scenarios.TEST_SHAKE_15:
    return lift + [("shake_15", HOLD_STEPS, 15.0)]
  return lift + [("hold", HOLD_STEPS, 0.0), ("shake_12", HOLD_STEPS, 12.0),
                 ("shake_15", HOLD_STEPS, 15.0)]


def _object_workspace(area):
  """``area`` (or the default) as ((x_low, x_high), (y_low, y_high)), checked."""
  if area is None:
    return initial_states.OBJECT_WORKSPACE
  try:
    (x_low, x_high), (y_low, y_high) = ((float(a), float(b)) for a, b in area)
  except (TypeError, ValueError):
    raise ValueError(f"object_workspace must be ((x_low, x_high), (y_low, y_high)), "
                     f"got {area!r}") from None
  if not (OBJECT_BOUNDS_X[0] <= x_low <= x_high <= OBJECT_BOUNDS_X[1]
          and OBJECT_BOUNDS_Y[0] <= y_low <= y_high <= OBJECT_BOUNDS_Y[1]):
    raise ValueError(f"object_workspace must be ordered ranges inside the object's bounds "
                     f"x {OBJECT_BOUNDS_X}, y {OBJECT_BOUNDS_Y}, got {area!r}")
  return (x_low, x_high), (y_low, y_high)


class GraspTask(GraspWorld):
  """Reach, grasp and re-grasp with the paper's six-term reward.

  Args:
    scenario: a :class:`~graspsuite.tasks.scenarios.Scenario` or its name.
    test: evaluation test after the grasp phase (``scenarios.TESTS``);
      default: the scenario's.
    perception: key-point noise and partial view of the policy state.
    reward_weights: a :class:`~graspsuite.tasks.rewards.RewardWeights` or a
      mapping of term name to weight (missing terms keep the paper's weight).
    beta: training only: probability of the normal initial state.
    close_finger_share: training only: the share of the other episodes
      (``1 - beta``) that start in the close-finger state; the rest start in
      the shallow one (default :data:`DEFAULT_CLOSE_FINGER_SHARE`).
    contact_count: how n_con and n_c count (:data:`CONTACT_COUNTS`).
    lift_probability: training only: share of episodes that continue into a
      lift and a :data:`TRAIN_HOLD_STEPS` hold (dropping the object there
      ends the episode with discount 0).
    train_hold_steps: control steps of that hold (default
      :data:`TRAIN_HOLD_STEPS`).
    test_hand_motion: who moves the hand in the plane after the grasp phase
      (:data:`TEST_HAND_MOTIONS`).
    push_time: when a dynamic row's push acts (``scenarios.PUSH_TIMES``):
      at t = 0 (default) or at a start drawn as the training pushes'.
    train_push_at_start: training only: the share of training pushes that
      act at t = 0 in any horizontal direction, as the dynamic rows' do
      (their force still drawn from ``scenarios.TRAINING_PUSH_RANGE``);
      default 0: every push along an axis at a random time in the first
      half, the paper's.
    stable_speed_frame: against what the stable-grasp test (the recovery
      time) measures the object's speed (:data:`STABLE_SPEED_FRAMES`).
    stable_break_steps: control steps in a row that the stable-grasp test
      may fail without ending the stable grasp (default
      :data:`STABLE_BREAK_STEPS`; 0: its first failure ends it).
    randomization: factors of the world drawn every episode, a mapping of
      factor to ``[low, high]`` or a distribution, or a
      :class:`~graspsuite.tasks.randomization.Randomization` (default: none).
    object_workspace: ``((x_low, x_high), (y_low, y_high))``, m: where the
      random placement stands the object (default
      :data:`~graspsuite.tasks.initial_states.OBJECT_WORKSPACE`); inside
      :data:`OBJECT_BOUNDS`. A range of one value fixes that coordinate.
    **world_kwargs: mount, prop, ycb_root, breakaway, privileged_observables,
      floating_yaw_range.
  """

  def __init__(self, scenario="static", test=None, perception: PerceptionSettings | None = None,
               reward_weights=None, beta: float = DEFAULT_BETA,
               close_finger_share: float = DEFAULT_CLOSE_FINGER_SHARE,
               contact_count: str = "regions",
               lift_probability: float = 0.0, train_hold_steps: int = TRAIN_HOLD_STEPS,
               test_hand_motion: str = "robot", push_time: str = scenarios.PUSH_AT_START,
               train_push_at_start: float = 0.0, stable_speed_frame: str = "hand",
               stable_break_steps: int = STABLE_BREAK_STEPS, randomization=None,
               object_workspace=None, **world_kwargs):
    if isinstance(scenario, str):
      if scenario not in scenarios.SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; valid: {', '.join(scenarios.SCENARIOS)}")
      scenario = scenarios.SCENARIOS[scenario]
    test = scenario.default_test if test is None else test
    if test not in scenarios.TESTS:
      raise ValueError(f"unknown test {test!r}; valid: {', '.join(scenarios.TESTS)}")
    if not 0.0 <= beta <= 1.0:
      raise ValueError(f"beta must lie in [0, 1], got {beta}")
    if not 0.0 <= close_finger_share <= 1.0:
      raise ValueError(f"close_finger_share must lie in [0, 1], got {close_finger_share}")
    if contact_count not in CONTACT_COUNTS:
      raise ValueError(f"unknown contact_count {contact_count!r}; valid: {', '.join(CONTACT_COUNTS)}")
    if not 0.0 <= lift_probability <= 1.0:
      raise ValueError(f"lift_probability must lie in [0, 1], got {lift_probability}")
    if test_hand_motion not in TEST_HAND_MOTIONS:
      raise ValueError(f"unknown test_hand_motion {test_hand_motion!r}; valid: "
                       f"{', '.join(TEST_HAND_MOTIONS)}")
    if push_time not in scenarios.PUSH_TIMES:
      raise ValueError(f"unknown push_time {push_time!r}; valid: {', '.join(scenarios.PUSH_TIMES)}")
    if not 0.0 <= train_push_at_start <= 1.0:
      raise ValueError(f"train_push_at_start must lie in [0, 1], got {train_push_at_start}")
    if stable_speed_frame not in STABLE_SPEED_FRAMES:
      raise ValueError(f"unknown stable_speed_frame {stable_speed_frame!r}; valid: "
                       f"{', '.join(STABLE_SPEED_FRAMES)}")
    if int(stable_break_steps) != stable_break_steps or stable_break_steps < 0:
      raise ValueError(f"stable_break_steps must be a whole number of steps >= 0, got "
                       f"{stable_break_steps}")
    if int(train_hold_steps) < 1:
      raise ValueError(f"train_hold_steps must be at least 1, got {train_hold_steps}")
    if lift_probability > 0 and test != scenarios.TEST_NONE:
      raise ValueError("lift_probability is for training episodes; it needs test='none'")
    self._object_workspace = _object_workspace(object_workspace)
    super().__init__(**world_kwargs)
    self._scenario = scenario
    self._test = test
    self._contact_count = contact_count
    self._lift_probability = float(lift_probability)
    self._test_hand_motion = test_hand_motion
    self._push_time = push_time
    self._train_push_at_start = float(train_push_at_start)
    self._stable_speed_frame = stable_speed_frame
    self._grasp_only_phases = [("grasp", GRASP_STEPS, 0.0)] + _test_phases(test)
    self._training_lift_phases = [("grasp", GRASP_STEPS, 0.0), ("lift", LIFT_STEPS, 0.0),
                                  ("hold", int(train_hold_steps), 0.0)]
    self._phases = self._grasp_only_phases
    self._perception = perception or PerceptionSettings()
    self._episode_perception = self._perception  # with the episode's noise where randomised
    self._randomization = (randomization if isinstance(randomization, Randomization)
                           else Randomization(randomization))
    self._randomization.bind(self.prop.root_body, self.prop.geoms,
                             self.root_entity.mjcf_model.find_all("geom"), self.hand.actuators,
                             prop_scalable=isinstance(self.prop, PrimitiveProp))
    # Latency lines where latency is randomised (graspsuite.tasks.latency): the
    # robot starts from the neutral action, the policy from the first state.
    factors = self._randomization.factors
    self._action_line = (DelayLine(len(ACTION_MINIMUM), initial=np.zeros(len(ACTION_MINIMUM)))
                         if "action_latency" in factors else None)
    self._state_line = (DelayLine(POLICY_OBSERVATION_SIZE)
                        if "observation_latency" in factors else None)
    self._seen = None  # (step key, the policy state as the policy sees it)
    if isinstance(reward_weights, rewards.RewardWeights):
      self._weights = reward_weights
    else:
      self._weights = rewards.RewardWeights.from_mapping(reward_weights)
    self._weight_array = self._weights.as_array()
    # One step of the episode's bookkeeping (advance_episodes), on this
    # task's row of an EpisodeState: its own, or a batch driver's.
    self._stable_breaks = np.full(1, int(stable_break_steps), dtype=np.int64)
    self._step_inputs = (np.zeros(1, dtype=np.bool_), np.zeros(1, dtype=np.bool_),
                         np.zeros(1, dtype=np.bool_), np.zeros((1, 3)),
                         np.zeros(1, dtype=np.bool_), np.zeros((1, len(rewards.TERM_NAMES))),
                         np.zeros((1, len(rewards.TERM_NAMES))), np.zeros(1), np.zeros(1),
                         np.zeros(1, dtype=np.bool_))
    self._push_force = np.zeros(3)
    self.use_episode_state(EpisodeState(1), 0)
    self._beta = float(beta)
    self._close_finger_share = float(close_finger_share)
    self._random = np.random.RandomState(0)
    self._episode = 0
    self._geom_masks = PerModel(self._lookup_geom_masks)
    self._perceived = None  # (step key, observed points, X_r, d, policy state)
    self._measured = None  # (step key, key points, contact counts, reward terms, stable grasp)
    self._safety = None  # (step key, robot_safety flags) stored by a batch reader
    self._hull_test = rewards.ConvexHullTest()  # keeps the hand hull's facets between steps
    self._indices = PerModel(self._lookup_indices)
    self._add_policy_observables()
    self._reset_episode_state()

  # Observables.

  def _add_policy_observables(self):
    # The paper's state S = {X_r, theta, q, d, F}, enabled by default.
    # Own instances: the entities' observables also serve the privileged set.
    # Each is its slice of the policy state as the policy sees it
    # (_seen_state: the current one, or an older one under observation latency).
    policy, start = collections.OrderedDict(), 0
    for key, size in POLICY_OBSERVATION_LAYOUT:
      policy[key] = observable.Generic(self._seen_slice(slice(start, start + size)))
      start += size
    for item in policy.values():
      item.enabled = True
    privileged = collections.OrderedDict([
        ("privileged/key_points", observable.Generic(self.key_points)),
        ("privileged/object_orientation", self.prop.observables.orientation),
        ("privileged/contact_counts", observable.Generic(self._contact_counts)),
        ("privileged/reward_terms", observable.Generic(self.reward_term_values)),
    ])
    enable_privileged = any(o.enabled for o in self.task_observables.values())
    for item in privileged.values():
      item.enabled = enable_privileged
    # Policy state first, then the privileged set of the world.
    self._task_observables = collections.OrderedDict(
        list(policy.items()) + list(self._task_observables.items()) + list(privileged.items()))

  @property
  def policy_observation_keys(self):
    """Keys of the paper's state, in order: X_r, theta, q, d, F."""
    return POLICY_OBSERVATION_KEYS

  def policy_observation(self, physics):
    """The policy observables of the current step concatenated in
    :data:`POLICY_OBSERVATION_LAYOUT` order, (17,) float64: the values
    composer's observation holds under those keys (one view per step, so the
    same noise draw; ``tests/test_step_state.py``), for drivers that skip
    composer's observation buffers."""
    return self._seen_state(physics).copy()

  def _seen_slice(self, part):
    def read(physics):
      return self._seen_state(physics)[part].copy()
    return read

  def _seen_state(self, physics):
    """The policy state (17,) as the policy sees it at the current step: the
    current :func:`perceive` state, or under observation latency the one of
    that many control steps before (the episode's first while it is younger)."""
    key, _, _, _, state = self._perception_of(physics)
    if self._state_line is None:
      return state
    if self._seen is None or self._seen[0] != key:
      self._seen = (key, self._state_line.push(state))
    return self._seen[1]

  # Accessors.

  @property
  def scenario(self):
    return self._scenario

  @property
  def object_workspace(self):
    """((x_low, x_high), (y_low, y_high)): where the random placement stands
    the object; settable between episodes (checked as the task kwarg)."""
    return self._object_workspace

  @object_workspace.setter
  def object_workspace(self, area):
    self._object_workspace = _object_workspace(area)

  @property
  def test(self):
    return self._test

  @property
  def perception(self):
    return self._perception

  @property
  def episode_perception(self):
    """The current episode's perception settings: :attr:`perception`, with the
    key-point noise and the count of visible points drawn where randomised."""
    return self._episode_perception

  @property
  def randomization(self):
    """The :class:`~graspsuite.tasks.randomization.Randomization` of this task;
    its ``values`` are the current episode's draws."""
    return self._randomization

  @property
  def reward_weights(self):
    return self._weights

  @property
  def beta(self):
    return self._beta

  @property
  def contact_count(self):
    return self._contact_count

  @property
  def stable_speed_frame(self):
    """Against what the stable-grasp test measures the object's speed
    (:data:`STABLE_SPEED_FRAMES`)."""
    return self._stable_speed_frame

  @property
  def stable_break_steps(self):
    """Control steps in a row that the stable-grasp test may fail without
    ending the stable grasp."""
    return int(self._stable_breaks[0])

  @property
  def lift_probability(self):
    return self._lift_probability

  @property
  def test_hand_motion(self):
    return self._test_hand_motion

  @property
  def episode_steps(self):
    """Control steps of this episode (grasp phase plus test or training-lift phases)."""
    return int(self._counters[episode_state.EPISODE_STEPS])

  @property
  def phase(self):
    return self._phases[self._counters[PHASE_INDEX]][0]

  @property
  def step_count(self):
    return int(self._counters[STEP])

  @property
  def reward_terms(self):
    """Unweighted terms of the last reward, by name (for logging)."""
    return collections.OrderedDict(zip(rewards.TERM_NAMES, self.reward_term_array))

  @property
  def reward_term_array(self):
    """The same terms as an array in :data:`~graspsuite.tasks.rewards.TERM_NAMES`
    order (a fresh copy)."""
    if self._measured is None:
      return np.zeros(len(rewards.TERM_NAMES))
    return self._measured[3].copy()

  @property
  def stable_grasp_now(self):
    """True while the grasp phase's current stable grasp lasts (see STABLE_SPEED)."""
    return not np.isnan(self._times[STABLE_SINCE])

  @property
  def episode_metrics(self):
    """What an evaluator reads at the end of an episode (see module docstring)."""
    def time(column):
      value = float(self._times[column])
      return None if np.isnan(value) else value
    metrics = dict(self._metrics)
    metrics["terminated_by"] = FAILURE_NAMES[self._counters[FAILURE]]
    for name, result in zip(RESULT_NAMES, self._results.tolist()):
      metrics[name] = None if result == episode_state.UNTESTED else bool(result)
    metrics["failure_event_time"] = time(FAILURE_EVENT_TIME)
    metrics["stable_grasp_time"] = time(STABLE_GRASP_TIME)
    metrics["recovery_time"] = time(RECOVERY_TIME)
    metrics["steps"] = self.step_count
    return metrics

  def use_episode_state(self, state, row):
    """Keeps this task's episode bookkeeping in row ``row`` of ``state``
    (an :class:`~graspsuite.tasks.episode_state.EpisodeState`), carrying
    over the current episode's: a batch driver advances many tasks' rows
    in one call."""
    current = getattr(self, "_episode_state", None)
    if current is not None and current is not state:
      state.copy_row(row, current, self._episode_row)
    self._episode_state, self._episode_row = state, int(row)
    self._counters = state.counters[row]
    self._times = state.times[row]
    self._results = state.results[row]
    self._episode_rows = tuple(field[row:row + 1] for field in state.fields())

  @property
  def episode_state(self):
    """(:class:`~graspsuite.tasks.episode_state.EpisodeState`, row) of this
    task's episode bookkeeping."""
    return self._episode_state, self._episode_row

  @property
  def disturbance_log(self):
    """[(start time s, duration s, force vector N)] of this episode's pushes."""
    return self._episode_state.push_log(self._episode_row)

  # Episode.

  def _reset_episode_state(self):
    """A fresh episode of :attr:`_phases` in this task's bookkeeping row."""
    self._moved_out = False
    self._metrics = {"scenario": self._scenario.name, "test": self._test,
                     "initial_state": None}
    self._episode_state.start(self._episode_row,
                              [(name, steps) for name, steps, _ in self._phases], 0.0)

  def initialize_episode(self, physics, random_state):
    self._random = random_state
    self._episode += 1
    if self._randomization:  # first, so that the placement settles the varied object
      self._randomization.apply(physics, random_state)
      self._episode_perception = dataclasses.replace(
          self._perception,
          noise_std=self._randomization.value("key_point_noise", self._perception.noise_std),
          num_visible=int(self._randomization.value("visible_key_points",
                                                    self._perception.num_visible)))
    self.object_scale = self._randomization.value("object_size", 1.0)
    if self._action_line is not None:
      self._action_line.reset(self._randomization.value("action_latency", 0))
    if self._state_line is not None:
      self._state_line.reset(self._randomization.value("observation_latency", 0))
    self._perceived = self._measured = self._safety = self._seen = None
    self._phases = self._grasp_only_phases
    if self._lift_probability > 0 and random_state.uniform() < self._lift_probability:
      self._phases = self._training_lift_phases
    self._reset_episode_state()
    self.lift_velocity = 0.0
    self.hand.reset_coupling(physics)
    physics.data.xfrc_applied[:] = 0.0
    state = self._scenario.initial_state
    if state == scenarios.TRAINING_MIX:
      state = (scenarios.RANDOM_PLACEMENT if random_state.uniform() < self._beta
               else self._special_state(random_state))
    initial_states.PLACERS[state](self, physics, random_state)
    self._metrics["initial_state"] = state
    self._episode_state.resting_centre[self._episode_row] = self.object_scale * (
        self.prop.resting_height + self.prop.bbox_offset[2])
    self._plan_disturbances(random_state)
    if self._scenario.recovery_from == "start" or (
        self._scenario.initial_state == scenarios.TRAINING_MIX and state != "random"):
      self._times[FAILURE_EVENT_TIME] = 0.0

  def _special_state(self, random_state):
    """Close-finger or shallow, the first with the task's ``close_finger_share``."""
    special = [scenarios.CLOSE_FINGER, scenarios.SHALLOW]
    if self._close_finger_share == DEFAULT_CLOSE_FINGER_SHARE:
      return random_state.choice(special)  # the draw of every run before the setting
    share = self._close_finger_share
    return random_state.choice(special, p=[share, 1.0 - share])

  def _plan_disturbances(self, random_state):
    kind = self._scenario.disturbance
    scale = self._randomization.value("push_force", 1.0)
    first_half = (0.0, 0.5 * GRASP_STEPS * self.control_timestep)  # the paper's training pushes
    if kind == scenarios.TRAINING_PUSH and self._train_push_at_start and (
        random_state.uniform() < self._train_push_at_start):  # no draw at the default 0
      direction = _any_horizontal_direction(random_state)
      force = scale * random_state.uniform(*scenarios.TRAINING_PUSH_RANGE) * direction
      self._add_push(0.0, scenarios.PUSH_DURATION, force)
    elif kind == scenarios.TRAINING_PUSH:
      start = random_state.uniform(*first_half)
      force = scale * random_state.uniform(*scenarios.TRAINING_PUSH_RANGE) * _LATERAL_DIRECTIONS[
          random_state.randint(4)]
      self._add_push(start, scenarios.PUSH_DURATION, force)
    elif kind == scenarios.INITIAL_PUSH:
      force = scale * self._scenario.push_force * _any_horizontal_direction(random_state)
      start = 0.0
      if self._push_time == scenarios.PUSH_AS_TRAINING:
        start = random_state.uniform(*first_half)
      self._add_push(start, scenarios.PUSH_DURATION, force)
    # Shake pushes of the test phases.
    start = GRASP_STEPS * self.control_timestep
    for name, steps, magnitude in self._phases[1:]:
      duration = steps * self.control_timestep
      if magnitude > 0:
        for k in range(int(round(duration / scenarios.SHAKE_PERIOD))):
          direction = random_state.normal(size=3)
          direction /= np.linalg.norm(direction)
          self._add_push(start + k * scenarios.SHAKE_PERIOD, scenarios.PUSH_DURATION,
                         magnitude * direction)
      start += duration

  def before_step(self, physics, action, random_state):
    super().before_step(physics, self.prepare_action(action), random_state)
    self.apply_pushes(physics)

  def prepare_action(self, action):
    """The first part of :meth:`before_step`: sets this step's lift speed
    (:attr:`lift_velocity`) and returns the action as the world then applies
    it: under action latency the command of that many steps before (the
    neutral action while the episode is younger); in the test phases the
    robot holds the hand's planar pose unless ``test_hand_motion="policy"``
    (the fingers act as commanded)."""
    self.lift_velocity = LIFT_SPEED if self.phase == "lift" else 0.0
    if np.shape(action) != ACTION_MINIMUM.shape:
      return action  # for the world's clip to refuse, showing it
    if self._action_line is not None:
      action = self._action_line.push(action)
    if self._test_hand_motion == "robot" and self.phase != "grasp":
      action = np.array(action, dtype=float)
      action[_PLANAR] = 0.0
    return action

  def _add_push(self, start, duration, force):
    self._episode_state.add_push(self._episode_row, start, duration, force)

  def apply_pushes(self, physics):
    """The last part of :meth:`before_step`: this step's pushes on the object
    (:func:`~graspsuite.tasks.episode_state.push_force`)."""
    state, row, force = self._episode_state, self._episode_row, self._push_force
    push_force(self._counters[STEP], self.control_timestep, state.push_starts[row],
               state.push_durations[row], state.push_forces[row],
               self._counters[episode_state.NUM_PUSHES], force)
    physics.data.xfrc_applied[self.prop_body_id(physics), :3] = force

  def after_step(self, physics, random_state):
    """The step's bookkeeping (:func:`~graspsuite.tasks.episode_state.advance_episodes`
    on this task's row): phases, stable grasp, held object, safety, recovery
    time, and so the discount and episode end that :meth:`get_discount` and
    :meth:`should_terminate_episode` then give."""
    del random_state  # Unused.
    self.check_move_out(physics)
    stable, joint_limit, collision, centre, diverged, terms, weights, reward, discount, last = (
        self._step_inputs)  # terms and weights stay zero: the reward is get_reward's
    if self.checks_robot_safety:
      joint_limit[0], collision[0] = self.robot_failures(physics)
    centre[0] = physics.data.site_xpos[self._indices(physics)["centre_site"]]
    # The state is measured where the grasp phase's stable-grasp test needs it;
    # the reward composer asks for with get_reward (the kernel's is not used).
    stable[0] = self.phase == "grasp" and self.stable_grasp_measured(physics)
    advance_episodes(*self._episode_rows, self.control_timestep, stable, self._stable_breaks,
                     joint_limit, collision, self.checks_robot_safety, centre, OBJECT_BOUNDS,
                     HELD_HEIGHT, diverged, terms, weights, reward, discount, last)

  @property
  def move_out_pending(self):
    """True while this episode's move-out push (dynamic re-grasp) may still come."""
    return self._scenario.disturbance == scenarios.MOVE_OUT and not self._moved_out

  def check_move_out(self, physics):
    """The part of a step's bookkeeping that stays in Python, run before
    :func:`~graspsuite.tasks.episode_state.advance_episodes`: in the grasp
    phase of a dynamic re-grasp, the first time the hand comes near the
    object (after :data:`scenarios.MOVE_OUT_EARLIEST`), plans the push that
    moves it out of the hand."""
    if self.move_out_pending and self.phase == "grasp":
      self._maybe_move_out(physics, (int(self._counters[STEP]) + 1) * self.control_timestep)

  def _maybe_move_out(self, physics, time):
    if time < scenarios.MOVE_OUT_EARLIEST:
      return
    hand_points = physics.data.site_xpos[self._indices(physics)["grasp_sites"]]
    points = self.key_points(physics)
    nearest = rewards.nearest_distances(hand_points, points).min()
    if nearest >= scenarios.MOVE_OUT_TRIGGER_DISTANCE:
      return
    normal = physics.bind(self.hand.palm_site).xmat.reshape(3, 3)[:, 2]
    heading = np.arctan2(normal[1], normal[0]) + self._random.uniform(
        -scenarios.MOVE_OUT_HALF_ANGLE, scenarios.MOVE_OUT_HALF_ANGLE)
    force = (self._randomization.value("push_force", 1.0) * scenarios.MOVE_OUT_FORCE
             * np.array([np.cos(heading), np.sin(heading), 0.0]))
    self._add_push(time, scenarios.PUSH_DURATION, force)
    self._moved_out = True
    self._times[FAILURE_EVENT_TIME] = time
    self._times[STABLE_SINCE] = np.nan

  def stable_grasp_measured(self, physics):
    """The stable-grasp test of the current state (see :data:`STABLE_SPEED`)."""
    return self._measurements(physics)[4]

  def physics_diverged(self):
    """The environment found the physics unstable this step: the episode ends here."""
    self._counters[FAILURE] = PHYSICS

  @property
  def physics_failed(self):
    """True once this episode ended on unstable physics."""
    return self._counters[FAILURE] == PHYSICS

  def should_terminate_episode(self, physics):
    del physics  # Unused.
    return bool(self._counters[FAILURE] or self._counters[STEP] >= self._counters[
        episode_state.EPISODE_STEPS])

  def get_discount(self, physics):
    del physics  # Unused.
    return 0.0 if self._counters[FAILURE] else 1.0

  # Reward.

  def get_reward(self, physics):
    """The six terms weighted and summed (as :func:`advance_episodes` sums them)."""
    return float(weighted_reward(self.reward_term_values(physics), self._weight_array))

  def reward_term_values(self, physics):
    """The six unweighted terms of the current state, computed once per step."""
    return self._measurements(physics)[3]

  # State helpers.

  def _measurements(self, physics):
    """(step key, key points, contact counts, reward terms, stable grasp) of the
    current state: one compiled call per step (:func:`measure_state`)."""
    key = (self._episode, physics.time())
    if self._measured is None or self._measured[0] != key:
      points = np.empty((NUM_KEY_POINTS, 3))
      counts, terms = np.empty(2), np.empty(len(rewards.TERM_NAMES))
      arguments = self._measurement_inputs(physics)
      hull = self._hull_test
      _, stable = hull.with_faces(  # finds the faces anew when the hand's hull changed them
          lambda facets, fresh: measure_state(*arguments, facets, fresh, hull.tolerance,
                                              STABLE_SPEED, points, counts, terms),
          lambda: physics.data.site_xpos[self._indices(physics)["hull_sites"]])
      self._measured = (key, points, counts, terms, bool(stable))
    return self._measured

  def robot_safety(self, physics):
    """:meth:`GraspWorld.robot_safety`, taken from :meth:`store_measurements`
    where a batch reader stored it for the current state."""
    if self._safety is not None and self._safety[0] == (self._episode, physics.time()):
      return self._safety[1]
    return super().robot_safety(physics)

  def _measurement_inputs(self, physics):
    """The state arrays, ids and masks :func:`measure_state` reads, in its order."""
    data = physics.data
    contact = data.ptr.contact
    return [data.site_xpos, data.site_xmat, data.xpos, data.xmat, data.sensordata,
            contact.geom1, contact.geom2, *self.measurement_constants(physics),
            *self.object_box(physics)]

  def measurement_constants(self, physics):
    """The ids, masks and settings :func:`measure_state` reads after the
    contacts, in its order, up to the object's box: fixed by the compiled
    model and the task."""
    index = self._indices(physics)
    prop, inner, outer, _ = self._geom_masks(physics)
    return (index["grasp_sites"], index["hull_sites"], index["centre_site"], index["prop_body"],
            index["inner_sensors"], index["velocity"][0], index["palm_site"],
            index["palm_velocity"], self._stable_speed_frame == "hand", prop, inner, outer,
            self._contact_count == "regions")

  def object_box(self, physics):
    """(centre offset, half extents) of the object's box in its body frame
    this episode: its prop's, times :attr:`object_scale`."""
    index = self._indices(physics)
    if self.object_scale == 1.0:
      return index["bbox_offset"], index["half_extents"]
    return self.object_scale * index["bbox_offset"], self.object_scale * index["half_extents"]

  @property
  def object_half_extents(self):
    """Half sizes of the object's box along its body axes this episode, m."""
    return self.object_scale * self.prop.half_extents

  def key_points(self, physics):
    """(27, 3) the object's true key points at the current step (computed once per step)."""
    return self._measurements(physics)[1]

  def _perception_of(self, physics):
    """(step key, observed key points, X_r, d, policy state) of the current step:
    the noisy, partial view, drawn once per step (:func:`perceive`)."""
    key = (self._episode, physics.time())
    if self._perceived is None or self._perceived[0] != key:
      index, data = self._indices(physics), physics.data
      settings = self._episode_perception
      noise, noisy = draw_noise(settings, self._random)
      self._perceived = (key,) + perceive(
          self.key_points(physics), data.site_xpos[index["palm_site"]],
          data.site_xmat[index["palm_site"]], data.site_xpos[index["tip_sites"]], noise, noisy,
          settings.partial_view, settings.num_visible, data.qpos, index["finger_qpos"],
          data.sensordata, index["inner_sensors"])
    return self._perceived

  # Many worlds in one call (graspsuite.tasks.batch_state): a driver that
  # computes the step state of many worlds of one model together hands each
  # task its share, which the task's own code then finds cached.

  def step_state_layout(self, physics):
    """(ids and addresses, geom masks (prop, inner, outer, robot)) that the step
    state reads: fixed by the compiled model."""
    return self._indices(physics), self._geom_masks(physics)

  @property
  def hull_test(self):
    """The hand hull's :class:`~graspsuite.tasks.rewards.ConvexHullTest` (its faces persist)."""
    return self._hull_test

  def store_measurements(self, physics, key_points, counts, terms, stable, safety=None):
    """Takes the current step's :func:`measure_state` results, computed elsewhere
    on this world's arrays with this task's current hull faces, and where given
    its ``safety`` flags (:meth:`robot_safety`, on the arm)."""
    key = (self._episode, physics.time())
    self._measured = (key, key_points, counts, terms, bool(stable))
    if safety is not None:
      self._safety = (key, (bool(safety[0]), bool(safety[1])))

  def draw_perception_noise(self):
    """(noise, noisy) of the current step's view, from this task's random state."""
    return draw_noise(self._episode_perception, self._random)

  def store_perception(self, physics, observed, centre, distances, state):
    """Takes the current step's :func:`perceive` results, computed elsewhere on
    this world's arrays, this task's key points and its
    :meth:`draw_perception_noise`."""
    self._perceived = ((self._episode, physics.time()), observed, centre, distances, state)

  def _lookup_geom_masks(self, physics):
    """(prop, inner pads, outer hand parts, whole robot) geom masks."""
    robot = list(self.hand.inner_geoms) + list(self.hand.outer_geoms) + list(self.mount.geoms)
    return (geom_mask(physics, self.prop.geoms), geom_mask(physics, self.hand.inner_geoms),
            geom_mask(physics, self.hand.outer_geoms), geom_mask(physics, robot))

  def _contact_counts(self, physics):
    """(n_con, n_c): object contacts with inner pads and with outer hand parts,
    counted as :attr:`contact_count` says."""
    return self._measurements(physics)[2]

  def _lookup_indices(self, physics):
    """Element ids and sensor addresses of the compiled model."""
    def ids(elements):
      return np.array(physics.bind(list(elements)).element_id)
    hand, prop, model = self.hand, self.prop, physics.model
    touch = ids(hand.inner_touch_sensors)
    velocity = int(model.sensor_adr[physics.bind(prop.velocity_sensor).element_id])
    palm_velocity = model.sensor_adr[ids(hand.palm_velocity_sensors)]  # linear, angular
    return {
        "inner_sensors": model.sensor_adr[touch],  # touch sensors are 1-D
        "finger_qpos": np.array(physics.bind(hand.proximal_joints).qposadr),
        "velocity": np.arange(velocity, velocity + 3), "palm_velocity": palm_velocity,
        "grasp_sites": ids(hand.grasp_keypoint_sites), "hull_sites": ids(hand.hull_sites),
        "tip_sites": ids(hand.fingertip_sites), "palm_site": int(ids([hand.palm_site])[0]),
        "centre_site": int(ids([prop.centre_site])[0]),
        "prop_body": int(ids([prop.root_body])[0]),
        "bbox_offset": np.asarray(prop.bbox_offset, dtype=float),
        "half_extents": np.asarray(prop.half_extents, dtype=float),
    }

  def prop_robot_contacts(self, physics):
    """Contacts between the object and any robot geom (hand or arm)."""
    prop, _, _, robot = self._geom_masks(physics)
    return count_contacts(physics, prop, robot)

  def prop_body_id(self, physics):
    """The object's root body id in ``physics``' compiled model."""
    return self._indices(physics)["prop_body"]
