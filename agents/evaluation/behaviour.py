"""What a policy does in a trial's grasp phase, beyond whether it lifts.

The paper's ablation (its Table II and text) describes how policies trained
without a reward part fail: the hand stays away with its fingers open, the
fingers cage the cube instead of touching it, the hand moves the object
after grasping it, the outer links hit the object as the fingers open.
:func:`grasp_phase_measures` turns a trial's per-step privileged state into
numbers that show each of these; every evaluation trial records them
(``behaviour`` in ``evaluation.json``) and the summary averages them.
"""

from __future__ import annotations

import numpy as np

# Proximal finger angles below this are open (the hand starts at 0; a closed
# grasp of the cube holds them at 1.2-1.8 rad).
OPEN_FINGER_ANGLE = 0.5  # rad
# The end of the grasp phase the contact measures average over.
END_STEPS = 50  # 1 s at 50 Hz
TOPOLOGY_TERM = 3  # index of r_topology (n_in / 27) in graspsuite.tasks.rewards.TERM_NAMES
MEASURES = ("min_palm_distance", "end_palm_distance", "open_fingers_share",
            "contact_regions_end", "inside_share_end", "object_speed_held",
            "outer_contact_steps_opening", "grasped")


def grasp_phase_measures(palm, centre, velocity, finger_angles, contact_counts, terms, actions,
                         stable):
  """The measures of one grasp phase, from per-step arrays (T steps):
  ``palm`` and ``centre`` (T, 3) positions [m], ``velocity`` (T, 3) the
  object's [m/s], ``finger_angles`` (T, 3) [rad], ``contact_counts`` (T, 2)
  (inner regions, outer regions touching the object), ``terms`` (T, 6) the
  unweighted reward terms, ``actions`` (T, 6) the commands, ``stable`` (T,)
  the stable-grasp test. Returns a dict of :data:`MEASURES`:

  * ``min_palm_distance``, ``end_palm_distance``: palm to object centre, the
    closest and at the phase's end [m] (reach);
  * ``open_fingers_share``: the share of steps with every finger open;
  * ``contact_regions_end``, ``inside_share_end``: the inner regions
    touching the object, and the share of its key points inside the hand's
    hull, over the last second (touching against caging);
  * ``object_speed_held``: the object's mean speed from the first stable
    step on [m/s] (None without one): moving the object after the grasp;
  * ``outer_contact_steps_opening``: steps in which an outer region touches
    the object while the fingers are commanded to open (mean finger torque
    below zero);
  * ``grasped``: whether any step held a stable grasp.
  """
  palm, centre = np.asarray(palm, float), np.asarray(centre, float)
  distance = np.linalg.norm(palm - centre, axis=1)
  angles = np.asarray(finger_angles, float)
  counts = np.asarray(contact_counts, float)
  terms = np.asarray(terms, float)
  stable = np.asarray(stable, bool)
  opening = np.asarray(actions, float)[:, 3:].mean(axis=1) < 0.0
  end = slice(max(0, len(distance) - END_STEPS), len(distance))
  held = np.flatnonzero(stable)
  speed = np.linalg.norm(np.asarray(velocity, float), axis=1)
  return {
      "min_palm_distance": float(distance.min()),
      "end_palm_distance": float(distance[-1]),
      "open_fingers_share": float(np.mean((angles < OPEN_FINGER_ANGLE).all(axis=1))),
      "contact_regions_end": float(counts[end, 0].mean()),
      "inside_share_end": float(terms[end, TOPOLOGY_TERM].mean()),
      "object_speed_held": float(speed[held[0]:].mean()) if held.size else None,
      "outer_contact_steps_opening": int(np.sum((counts[:, 1] > 0) & opening)),
      "grasped": bool(held.size),
  }


def mean_measures(behaviours):
  """The mean of each measure over trials (those with a value), or None."""
  result = {}
  for name in MEASURES:
    values = [b[name] for b in behaviours if b is not None and b.get(name) is not None]
    result[name] = float(np.mean(values)) if values else None
  return result
