"""A grasp episode's control-step bookkeeping, as one compiled call over arrays.

After every control step a grasp task advances its episode: the step and
phase counters, the stable-grasp clock of the grasp phase, the held test of
the scored test phases (the object's centre 0.1 m above where it stood), the
safety checks (an arm joint at its limit, self-collision, the object out of
its box) and the phase's end. :func:`advance_episode` does it for one world
on its state arrays (:data:`COUNTERS` and the episode's phase table);
:class:`~graspsuite.tasks.grasp.GraspTask` runs it for itself and the batched
backend (:func:`advance_worlds`) for all its worlds in one call, so the two
cannot drift. What follows from its result (the episode metrics, the
recovery time, the failure's name) stays the task's Python, run only when a
phase ends or the episode fails.
"""

from __future__ import annotations

import numba
import numpy as np

# The counters of an episode (float64 slots of a task's state array).
STEP, PHASE, PHASE_STEP, STABLE_SINCE, REST_CENTRE_Z, NUM_PHASES = range(6)
COUNTERS = 6
# A phase table: row 0 the steps of each phase, row 1 its kind.
MAX_PHASES = 5  # grasp, lift, hold, shake 12 N, shake 15 N
GRASP, LIFT, SCORED = range(3)  # kinds: the held test scores hold and shake phases
# Failure codes, in the order the checks run (0: none).
FAILURES = (None, "dropped", "joint_limit", "self_collision", "object_left_workspace")
DROPPED, JOINT_LIMIT, SELF_COLLISION, LEFT_WORKSPACE = range(1, 5)


def new_state():
  """(counters, phase table) of a task before its first episode."""
  counters = np.zeros(COUNTERS)
  counters[STABLE_SINCE] = np.nan
  return counters, np.zeros((2, MAX_PHASES), dtype=np.int64)


@numba.njit(cache=True)
def advance_episode(counters, phases, stable, centre, check_robot, joint_limit, collision, bounds,
                    held_height, control_dt):
  """Advances one episode by the control step just taken.

  ``counters`` (:data:`COUNTERS`) and ``phases`` (2, :data:`MAX_PHASES`) are
  the episode's state, updated in place; ``stable`` the stable-grasp test of
  the new state; ``centre`` the object's centre (3,); ``check_robot`` whether
  the arm's checks apply, with ``joint_limit`` and ``collision`` their
  results; ``bounds`` (x low, x high, y low, y high) the object's box.

  Returns (failure code, index of the phase that ended or -1, True if it was
  the last): a failure (:data:`FAILURES`) ends the episode; a phase ends when
  its steps are done and none failed.
  """
  counters[STEP] += 1.0
  counters[PHASE_STEP] += 1.0
  time = counters[STEP] * control_dt
  phase = int(counters[PHASE])
  kind = phases[1, phase]
  failure = 0
  if kind == GRASP:
    if stable:
      if np.isnan(counters[STABLE_SINCE]):
        counters[STABLE_SINCE] = time
    else:
      counters[STABLE_SINCE] = np.nan
  elif kind == SCORED and not centre[2] - counters[REST_CENTRE_Z] > held_height:
    failure = DROPPED
  if failure == 0:
    if check_robot and joint_limit:
      failure = JOINT_LIMIT
    elif check_robot and collision:
      failure = SELF_COLLISION
    elif not (bounds[0] <= centre[0] <= bounds[1] and bounds[2] <= centre[1] <= bounds[3]):
      failure = LEFT_WORKSPACE
  if failure != 0 or counters[PHASE_STEP] < phases[0, phase]:
    return failure, -1, False
  if phase + 1 < counters[NUM_PHASES]:
    counters[PHASE] = phase + 1
    counters[PHASE_STEP] = 0.0
    return 0, phase, False
  return 0, phase, True


@numba.njit(cache=True)
def advance_worlds(worlds, counters, phases, stable, site_xpos, centre_site, check_robot,
                   joint_limit, collision, bounds, held_height, control_dt, failure, ended, last):
  """:func:`advance_episode` of each world ``i`` in ``worlds``: its state rows
  ``counters[i]``, ``phases[i]``, its object centre ``site_xpos[i][centre_site]``,
  its flags at ``i``; the results into ``failure``, ``ended``, ``last``."""
  for i in worlds:
    failure[i], ended[i], last[i] = advance_episode(
        counters[i], phases[i], stable[i], site_xpos[i][centre_site], check_robot,
        joint_limit[i], collision[i], bounds, held_height, control_dt)
