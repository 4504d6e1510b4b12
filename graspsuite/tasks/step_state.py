"""What a grasp task reads from the physics each control step, in two compiled calls.

After the physics step the task needs, every control step, the object's 27
key points, the contact counts n_con and n_c, the six reward terms and the
stable-grasp test, and the policy needs its noisy, partial view of the key
points (the estimated centre in the hand frame and the fingertip distances).
Computed piece by piece from Python that is some twenty small calls, each
paying NumPy's or numba's per-call cost, which at these sizes (27 points, a
handful of contacts) exceeds the arithmetic. Here each half is one compiled
call over the raw ``mjData`` arrays:

* :func:`measure_state`: key points, contact counts, reward terms and the
  stable-grasp flag (no randomness);
* :func:`perceive`: the visible key points plus the noise the caller drew,
  the centre in the hand frame and the fingertip distances.

Both call the same kernels as the functions of
:mod:`~graspsuite.tasks.rewards`, :mod:`~graspsuite.tasks.perception`,
:mod:`~graspsuite.tasks.contacts` and :mod:`graspsuite.geometry`, in the same
order, so their numbers are those functions' bit for bit
(``tests/test_step_state.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.geometry import offset_box_key_points
from graspsuite.tasks.contacts import _count, _count_touching
from graspsuite.tasks.perception import centre_in_hand_frame, noisy_view
from graspsuite.tasks.rewards import _reward_terms_kernel, nearest_distances

# Stable grasp (GraspTask.STABLE_SPEED and its touch pads): inner pad order of
# the hand's touch sensors is palm, F1 proximal, F1 distal, F2 proximal, F2
# distal, F3 proximal, F3 distal.
_F12_PADS = (1, 2, 3, 4)
_F3_PADS = (5, 6)


@numba.njit(cache=True)
def measure_state(site_xpos, site_xmat, body_xpos, body_xmat, sensordata, geom1, geom2,
                  grasp_sites, hull_sites, centre_site, prop_body, inner_adr, velocity_adr,
                  palm_site, palm_velocity_adr, speed_in_hand, prop_mask, inner_mask, outer_mask,
                  count_regions, bbox_offset, half_extents, facets, fresh_facets, tolerance,
                  stable_speed, key_points, counts, terms):
  """Fills ``key_points`` (27, 3), ``counts`` (2,: n_con, n_c) and ``terms`` (6,).

  Returns (done, stable): ``done`` False if the hand hull's ``facets`` went
  stale (``terms`` unfinished and ``stable`` False: find them anew and call
  again with ``fresh_facets``); ``stable`` the stable-grasp test (pads of F3 and of F1 or
  F2 pressing, some inner pad touching, the object slower than
  ``stable_speed``: where ``speed_in_hand``, its speed against the hand's
  motion at its centre, from the palm's world-frame linear and angular
  velocity sensors at ``palm_velocity_adr``; else its speed in the world).
  """
  points = offset_box_key_points(body_xpos[prop_body], body_xmat[prop_body].reshape(3, 3),
                                 bbox_offset, half_extents)
  key_points[:, :] = points
  if count_regions:
    inner = _count_touching(geom1, geom2, prop_mask, inner_mask)
    outer = _count_touching(geom1, geom2, prop_mask, outer_mask)
  else:
    inner = _count(geom1, geom2, prop_mask, inner_mask)
    outer = _count(geom1, geom2, prop_mask, outer_mask)
  counts[0] = inner
  counts[1] = outer
  hand_points = np.empty((grasp_sites.shape[0], 3))
  hand_normals = np.empty((grasp_sites.shape[0], 3))
  for i in range(grasp_sites.shape[0]):
    for axis in range(3):
      hand_points[i, axis] = site_xpos[grasp_sites[i], axis]
      hand_normals[i, axis] = site_xmat[grasp_sites[i], 3 * axis + 2]  # local z, row-major
  hull = np.empty((hull_sites.shape[0], 3))
  for i in range(hull_sites.shape[0]):
    for axis in range(3):
      hull[i, axis] = site_xpos[hull_sites[i], axis]
  velocity = np.empty(3)
  for axis in range(3):
    velocity[axis] = sensordata[velocity_adr + axis]
  done = _reward_terms_kernel(hand_points, hand_normals, hull, facets, fresh_facets, tolerance,
                              points, site_xpos[centre_site].copy(), float(inner), float(outer),
                              velocity, terms)
  if not done:
    return False, False
  f3 = sensordata[inner_adr[_F3_PADS[0]]] + sensordata[inner_adr[_F3_PADS[1]]]
  f12 = (sensordata[inner_adr[_F12_PADS[0]]] + sensordata[inner_adr[_F12_PADS[1]]]
         + sensordata[inner_adr[_F12_PADS[2]]] + sensordata[inner_adr[_F12_PADS[3]]])
  speed = terms[5]  # the object's speed in the world (p_objVel)
  if speed_in_hand:
    speed = _speed_against_hand(velocity, site_xpos[centre_site], site_xpos[palm_site],
                                sensordata, palm_velocity_adr)
  return True, bool(inner > 0 and f3 > 0 and f12 > 0 and speed < stable_speed)


@numba.njit(cache=True)
def _speed_against_hand(velocity, centre, palm, sensordata, palm_velocity_adr):
  """|v - (v_palm + w_palm x (centre - palm))|: the object's speed against a
  point fixed to the hand at its centre (zero when it rests in the hand)."""
  lin, ang = palm_velocity_adr[0], palm_velocity_adr[1]
  rx, ry, rz = centre[0] - palm[0], centre[1] - palm[1], centre[2] - palm[2]
  wx, wy, wz = sensordata[ang], sensordata[ang + 1], sensordata[ang + 2]
  dx = velocity[0] - (sensordata[lin] + wy * rz - wz * ry)
  dy = velocity[1] - (sensordata[lin + 1] + wz * rx - wx * rz)
  dz = velocity[2] - (sensordata[lin + 2] + wx * ry - wy * rx)
  return np.sqrt(dx * dx + dy * dy + dz * dz)


@numba.njit(cache=True)
def perceive(key_points, palm, palm_xmat, tips, noise, noisy, partial, num_visible, qpos,
             finger_adr, sensordata, inner_adr):
  """The policy's view of the object and its whole state.

  Returns (observed points (k, 3), X_r (3,), d (3,), state (17,)). ``noise``
  (k, 3): the caller's draw, added where ``noisy``; ``partial``: only the
  ``num_visible`` key points facing the palm, else all 27. X_r is the observed
  points' mean relative to the palm in the hand's yaw frame (the heading of the
  palm normal, row-major ``palm_xmat`` elements 2 and 5); d the distance of
  each fingertip in ``tips`` (3, 3) to its nearest observed point. ``state``
  is the paper's S = {X_r, theta, q, d, F} in the policy observation's layout:
  X_r, the palm yaw theta, the finger joints ``qpos[finger_adr]``, d and the
  inner pad forces ``sensordata[inner_adr]``.
  """
  observed, _ = noisy_view(key_points, palm, noise, noisy, partial, num_visible)
  yaw = math.atan2(palm_xmat[5], palm_xmat[2])
  centre = centre_in_hand_frame(observed, palm, yaw)
  distances = nearest_distances(tips, observed)
  state = np.empty(3 + 1 + finger_adr.shape[0] + distances.shape[0] + inner_adr.shape[0])
  state[0:3] = centre
  state[3] = yaw
  k = 4
  for adr in finger_adr:
    state[k] = qpos[adr]
    k += 1
  for value in distances:
    state[k] = value
    k += 1
  for adr in inner_adr:
    state[k] = sensordata[adr]
    k += 1
  return observed, centre, distances, state
