"""A grasp episode's bookkeeping as arrays, advanced by one compiled kernel.

After every control step a :class:`~graspsuite.tasks.grasp.GraspTask` counts
the step, tracks the stable grasp of the grasp phase, tests the held object
in the scored test phases, checks the robot's safety and the workspace,
moves on through its phases, scores the recovery time, and then gives the
step's reward, discount and episode end. :func:`advance_episodes` does all of
it for many worlds in one call, over :class:`EpisodeState`'s arrays, one row
per world. A composer task owns a one-row state and calls the kernel on it;
the batched backend (:mod:`graspsuite.batched`) gathers its worlds' rows into
one state, which each task then reads and writes as its own row, and calls
the kernel once for all worlds. One definition of the episode logic, so the
two backends cannot drift (``tests/test_episode_state.py``,
``tests/test_batched.py``).

The state also holds each episode's push schedule, which
:func:`apply_pushes_of_worlds` (and a single task through :func:`push_force`)
turns into the force on the object before each step's physics.

What stays in Python: the dynamic re-grasp's move-out push (it draws from
the task's random state and adds to its push schedule), which runs before
the kernel for the worlds that have one pending.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)

# The phases of an episode, by kind (GraspTask's phase names).
PHASE_NAMES = ("grasp", "lift", "hold", "shake_12", "shake_15")
GRASP, LIFT, HOLD, SHAKE_12, SHAKE_15 = range(len(PHASE_NAMES))
MAX_PHASES = 5  # grasp, lift, hold, shake 12 N, shake 15 N (lift_and_shake)
# The result each scored phase sets (metrics "lift", "shake_12", "shake_15"):
# -1 where a kind is not scored.
RESULT_NAMES = ("lift", "shake_12", "shake_15")
_RESULT_OF_PHASE = np.array([-1, -1, 0, 1, 2], dtype=np.int64)
# Why an episode ended early (metrics "terminated_by"); 0: it did not.
FAILURE_NAMES = (None, "joint_limit", "self_collision", "object_left_workspace", "dropped",
                 "physics")
NO_FAILURE, JOINT_LIMIT, SELF_COLLISION, LEFT_WORKSPACE, DROPPED, PHYSICS = range(
    len(FAILURE_NAMES))

# Columns of EpisodeState.counters (int64) and .times (float64, NaN: none).
STEP, PHASE_INDEX, PHASE_STEP, FAILURE, NUM_PHASES, EPISODE_STEPS, NUM_PUSHES, BREAK_STEPS = (
    range(8))
STABLE_SINCE, FAILURE_EVENT_TIME, STABLE_GRASP_TIME, RECOVERY_TIME = range(4)
# Results (int8): -1 not tested, 0 failed, 1 passed.
UNTESTED = -1
# Pushes an episode may plan: the lift-and-shake test's 20 shake pushes, the
# push of a dynamic row or of training, the dynamic re-grasp's move-out push.
MAX_PUSHES = 32


class EpisodeState:
  """The bookkeeping of ``num_worlds`` episodes, one row each.

  Attributes (arrays, row ``i`` is world ``i``):
    counters: (N, 8) int64: step, phase index, step within the phase, the
      failure (:data:`FAILURE_NAMES` index), number of phases, episode steps,
      number of pushes, steps the stable-grasp test has failed in a row.
    times: (N, 4) float64 in seconds, NaN for none: since when the current
      stable grasp lasts, the failure event, the grasp phase's last stable
      grasp (its start), the recovery time.
    results: (N, 3) int8: lift, shake 12 N, shake 15 N (-1 untested, 0, 1).
    phase_kinds, phase_steps: (N, :data:`MAX_PHASES`) int64: each phase's
      kind (:data:`PHASE_NAMES` index) and length in control steps.
    resting_centre: (N,) the object's centre height where it stood.
    push_starts, push_durations: (N, :data:`MAX_PUSHES`) seconds; push_forces
      (N, :data:`MAX_PUSHES`, 3) newtons: the planned pushes on the object.
  """

  def __init__(self, num_worlds):
    n = int(num_worlds)
    if n < 1:
      raise ValueError(f"num_worlds must be at least 1, got {num_worlds}")
    self.counters = np.zeros((n, 8), dtype=np.int64)
    self.times = np.full((n, 4), np.nan)
    self.results = np.full((n, len(RESULT_NAMES)), UNTESTED, dtype=np.int8)
    self.phase_kinds = np.zeros((n, MAX_PHASES), dtype=np.int64)
    self.phase_steps = np.zeros((n, MAX_PHASES), dtype=np.int64)
    self.resting_centre = np.zeros(n)
    self.push_starts = np.zeros((n, MAX_PUSHES))
    self.push_durations = np.zeros((n, MAX_PUSHES))
    self.push_forces = np.zeros((n, MAX_PUSHES, 3))

  @property
  def num_worlds(self):
    return len(self.counters)

  def fields(self):
    """The arrays, in :func:`advance_episodes`'s order."""
    return (self.counters, self.times, self.results, self.phase_kinds, self.phase_steps,
            self.resting_centre)

  def pushes(self):
    """The push schedule's arrays, in :func:`apply_pushes_of_worlds`'s order."""
    return self.push_starts, self.push_durations, self.push_forces

  def copy_row(self, i, source, j):
    """Row ``i`` becomes ``source``'s row ``j``."""
    for mine, theirs in zip(self.fields() + self.pushes(), source.fields() + source.pushes()):
      mine[i] = theirs[j]

  def add_push(self, i, start, duration, force):
    """Plans a push of ``force`` (3,) N on row ``i``'s object from ``start`` for
    ``duration`` seconds."""
    k = self.counters[i, NUM_PUSHES]
    if k >= MAX_PUSHES:
      raise ValueError(f"an episode plans at most {MAX_PUSHES} pushes")
    self.push_starts[i, k], self.push_durations[i, k] = start, duration
    self.push_forces[i, k] = force
    self.counters[i, NUM_PUSHES] = k + 1

  def push_log(self, i):
    """[(start s, duration s, force (3,) N)] of row ``i``'s planned pushes."""
    return [(float(self.push_starts[i, k]), float(self.push_durations[i, k]),
             self.push_forces[i, k].copy()) for k in range(self.counters[i, NUM_PUSHES])]

  def start(self, i, phases, resting_centre, failure_event_time=None):
    """A new episode in row ``i``: ``phases`` [(kind name, steps)]."""
    if not 1 <= len(phases) <= MAX_PHASES:
      raise ValueError(f"an episode has 1 to {MAX_PHASES} phases, got {len(phases)}")
    self.counters[i] = 0
    self.counters[i, NUM_PHASES] = len(phases)
    self.counters[i, EPISODE_STEPS] = sum(steps for _, steps in phases)
    self.times[i] = np.nan
    if failure_event_time is not None:
      self.times[i, FAILURE_EVENT_TIME] = failure_event_time
    self.results[i] = UNTESTED
    self.phase_kinds[i] = 0
    self.phase_steps[i] = 0
    self.push_starts[i] = self.push_durations[i] = 0.0
    self.push_forces[i] = 0.0
    for k, (name, steps) in enumerate(phases):
      self.phase_kinds[i, k] = PHASE_NAMES.index(name)
      self.phase_steps[i, k] = steps
    self.resting_centre[i] = resting_centre


@numba.njit(cache=True)
def weighted_reward(terms, weights):
  """The reward: the terms weighted and summed in term order."""
  total = 0.0
  for k in range(terms.shape[0]):
    total += terms[k] * weights[k]
  return total


@numba.njit(cache=True)
def push_force(step, control_timestep, starts, durations, forces, count, out):
  """``out`` (3,): the sum of the pushes that act in control step ``step`` (the
  first ``count`` of ``starts``, ``durations``, ``forces``). Forces act over
  whole control steps: a 0.3 s push spans 15 steps."""
  time = step * control_timestep + 1e-9
  out[:] = 0.0
  for k in range(count):
    if starts[k] <= time < starts[k] + durations[k]:
      for axis in range(3):
        out[axis] += forces[k, axis]


@numba.njit(cache=True)
def apply_pushes_of_worlds(counters, starts, durations, forces, control_timestep, xfrc_applied,
                           bodies):
  """Every world's :func:`push_force` of its current step, written as the
  force on its object's body (``xfrc_applied[i][bodies[i], :3]``)."""
  force = np.empty(3)
  for i in range(counters.shape[0]):
    push_force(counters[i, STEP], control_timestep, starts[i], durations[i], forces[i],
               counters[i, NUM_PUSHES], force)
    for axis in range(3):
      xfrc_applied[i][bodies[i], axis] = force[axis]


@numba.njit(cache=True)
def _safety_failure(joint_limit, collision, check_robot, x, y, bounds):
  """The failure code of the robot's and the object's state (0: none)."""
  if check_robot:
    if joint_limit:
      return JOINT_LIMIT
    if collision:
      return SELF_COLLISION
  if not (bounds[0] <= x <= bounds[1] and bounds[2] <= y <= bounds[3]):
    return LEFT_WORKSPACE
  return NO_FAILURE


@numba.njit(cache=True)
def advance_stable_grasp(counters, times, stable, stable_breaks, time):
  """One grasp-phase step of a world's stable grasp (its ``counters`` and
  ``times`` rows): it starts at ``time`` with a passed test, and ends once the
  test has failed in more than ``stable_breaks`` steps in a row."""
  if stable:
    counters[BREAK_STEPS] = 0
    if math.isnan(times[STABLE_SINCE]):
      times[STABLE_SINCE] = time
  else:
    counters[BREAK_STEPS] += 1
    if counters[BREAK_STEPS] > stable_breaks:
      times[STABLE_SINCE] = np.nan


@numba.njit(cache=True)
def _stable_since(tests, stable_breaks, control_timestep, reset_step):
  counters = np.zeros(BREAK_STEPS + 1, dtype=np.int64)
  times = np.full(RECOVERY_TIME + 1, np.nan)
  for step in range(1, tests.shape[0] + 1):
    if step == reset_step:
      times[STABLE_SINCE] = np.nan  # as GraspTask's move-out push does
    advance_stable_grasp(counters, times, tests[step - 1], stable_breaks, step * control_timestep)
  return times[STABLE_SINCE]


@numba.njit(cache=True)
def advance_episodes(counters, times, results, phase_kinds, phase_steps, resting_centre,
                     control_timestep, stable, stable_breaks, joint_limit, collision, check_robot,
                     centre, bounds, held_height, diverged, terms, weights, reward, discount,
                     last):
  """One control step of every world's episode, after its physics.

  Per world ``i``: counts the step; in the grasp phase the stable grasp
  (``stable[i]``) starts, or ends once the test has failed in more than
  ``stable_breaks[i]`` steps in a row (0: at its first failure); in a scored
  phase an object whose centre (``centre[i]``) sank to ``held_height`` above
  its resting height fails the phase (dropped); an arm joint at its limit or a self-collision (where
  ``check_robot``), or the object's centre outside ``bounds`` (x min, x max,
  y min, y max) ends the episode; a phase that has run its steps passes and
  the next begins, and after the last the recovery time is scored. Then
  ``reward[i]`` (the ``terms[i]`` weighted by ``weights[i]``), ``discount[i]``
  (0 after a failure) and ``last[i]``. A world whose physics ``diverged``
  ends with reward 0 and discount 0, as composer ends it.
  """
  for i in range(counters.shape[0]):
    c, t = counters[i], times[i]
    c[STEP] += 1
    c[PHASE_STEP] += 1
    time = c[STEP] * control_timestep
    kind = phase_kinds[i, c[PHASE_INDEX]]
    scored = _RESULT_OF_PHASE[kind]
    if kind == GRASP:
      advance_stable_grasp(c, t, stable[i], stable_breaks[i], time)
    elif scored >= 0 and not centre[i, 2] - resting_centre[i] > held_height:
      results[i, scored] = 0
      c[FAILURE] = DROPPED
    if c[FAILURE] == NO_FAILURE:
      c[FAILURE] = _safety_failure(joint_limit[i], collision[i], check_robot, centre[i, 0],
                                   centre[i, 1], bounds)
    if c[FAILURE] == NO_FAILURE and c[PHASE_STEP] >= phase_steps[i, c[PHASE_INDEX]]:
      if scored >= 0:
        results[i, scored] = 1
      if kind == GRASP:
        t[STABLE_GRASP_TIME] = t[STABLE_SINCE]
      if c[PHASE_INDEX] + 1 < c[NUM_PHASES]:
        c[PHASE_INDEX] += 1
        c[PHASE_STEP] = 0
      elif not (math.isnan(t[FAILURE_EVENT_TIME]) or math.isnan(t[STABLE_GRASP_TIME])):
        passed = True
        for r in range(results.shape[1]):
          if results[i, r] == 0:
            passed = False
        if passed:
          t[RECOVERY_TIME] = max(0.0, t[STABLE_GRASP_TIME] - t[FAILURE_EVENT_TIME])
    if diverged[i]:
      c[FAILURE] = PHYSICS
      reward[i], discount[i], last[i] = 0.0, 0.0, True
    else:
      reward[i] = weighted_reward(terms[i], weights[i])
      failed = c[FAILURE] != NO_FAILURE
      discount[i] = 0.0 if failed else 1.0
      last[i] = failed or c[STEP] >= c[EPISODE_STEPS]


def stable_runs(tests):
  """Run lengths of a grasp phase's per-step stable-grasp tests: a list of
  ``[passed, steps]`` pairs (``passed`` 0 or 1), in order."""
  runs = []
  for passed in tests:
    passed = int(bool(passed))
    if runs and runs[-1][0] == passed:
      runs[-1][1] += 1
    else:
      runs.append([passed, 1])
  return runs


def stable_grasp_start(runs, stable_breaks, control_timestep, reset_time=None):
  """When the stable grasp in force at the end of a grasp phase began, as
  :func:`advance_episodes` times it with ``stable_breaks`` allowed failed
  steps in a row (both step :func:`advance_stable_grasp`), from the phase's
  per-step tests (``runs``, as :func:`stable_runs` gives them); None where
  none was in force. ``reset_time``: the time of the step at which a failure
  event (the dynamic re-grasp's move-out push) ended any stable grasp before
  that step's test. One grasp phase's tests then give the recovery time under
  every tolerance."""
  tests = np.repeat([bool(passed) for passed, _ in runs],
                    [int(steps) for _, steps in runs]).astype(np.bool_)
  reset_step = -1 if reset_time is None else int(round(reset_time / control_timestep))
  since = _stable_since(tests, int(stable_breaks), float(control_timestep), reset_step)
  return None if math.isnan(since) else float(since)
