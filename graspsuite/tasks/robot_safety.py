"""The arm's safety checks, as one compiled call on the raw ``mjData`` arrays.

The paper ends an episode when the arm self-collides or reaches a joint
limit ("we set early termination signal of self-collision and hitting joint
limit"). After each control step a task on the arm asks both: is a joint
within 0.01 rad of its limit, and do two robot parts (arm links with each
other or with the hand) touch? :func:`safety_flags` answers both in one
call, for :class:`~graspsuite.tasks.grasp_world.GraspWorld` (world by world)
and for :class:`~graspsuite.tasks.batch_state.BatchStateReader` (all worlds
of a process in one call), so the two cannot drift. Whether the last IK step
had to hold a joint at its limit is the hand controller's flag, set before
the physics; the world adds it.
"""

from __future__ import annotations

import numba

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.tasks.contacts import _count

# A joint this close to its limit counts as at it, rad (0.57 deg): a joint the
# IK holds at its limit sits within it, the band of the servo's tracking
# error (tests/test_hand_motion.py, the folded elbow).
JOINT_LIMIT_MARGIN = 0.01


@numba.njit(cache=True)
def joints_outside(qpos, qpos_adr, lower, upper):
  """True if some ``qpos[qpos_adr[k]]`` lies below ``lower[k]`` or above ``upper[k]``."""
  for k in range(qpos_adr.shape[0]):
    q = qpos[qpos_adr[k]]
    if q < lower[k] or q > upper[k]:
      return True
  return False


@numba.njit(cache=True)
def safety_flags(qpos, geom1, geom2, qpos_adr, lower, upper, robot_mask):
  """(a joint outside ``[lower, upper]``, two geoms of ``robot_mask`` in contact)
  of the current state (``geom1``/``geom2``: the active contacts' geoms)."""
  return (joints_outside(qpos, qpos_adr, lower, upper),
          _count(geom1, geom2, robot_mask, robot_mask) > 0)
