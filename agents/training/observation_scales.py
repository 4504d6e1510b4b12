"""Fixed physical scales of the paper's state, for the observation normaliser.

Statistics of random-action rollouts miss the states that matter: random
actions almost never touch the cube, so the contact forces and the object's
height in the hand frame get a near-zero spread, and the first touch or the
lift drives them into the normaliser's clip. These scales come from the
physics instead, one per input, each in the input's own unit:

=====================  ======  ======  ===============================================
input                  centre  scale   why
=====================  ======  ======  ===============================================
object_position (m)    0       0.2     the hand-frame offset spans the 0.65 x 0.9 m
                                       workspace: at most about 0.8 m, i.e. 4 scales
hand_yaw (rad)         0       1.0     the yaw moves within about +-pi/2 of home
finger_angles (rad)    1.2     0.6     proximal joints span 0..2.44 rad (Barrett)
fingertip_distances    0.15    0.15    0 at touch; a far reach is about 0.8 m (4.3)
(m)
contact_forces (N)     log     2.0     log(1 + F / 1 N): a steady 2 N m grasp reads
                                       20-180 N per pad, impacts up to about 600 N
                                       (log 6.4); touch (1 N) stays visible (0.35)
=====================  ======  ======  ===============================================

``tests/test_observation_scales.py`` checks that every input of a scripted
grasp, lift and hold stays well inside the clip.
"""

from __future__ import annotations

import torch

from graspsuite.tasks.grasp import POLICY_OBSERVATION_LAYOUT

# key: (log-compressed, centre, scale). Centre and scale apply after the log.
PHYSICAL_SCALES = {
    "object_position": (False, 0.0, 0.2),
    "hand_yaw": (False, 0.0, 1.0),
    "finger_angles": (False, 1.2, 0.6),
    "fingertip_distances": (False, 0.15, 0.15),
    "contact_forces": (True, 0.0, 2.0),
}
def physical_statistics(layout=POLICY_OBSERVATION_LAYOUT):
  """(log_mask, loc, scale) tensors over the flat observation of ``layout``."""
  log_mask, loc, scale = [], [], []
  for key, size in layout:
    if key not in PHYSICAL_SCALES:
      raise ValueError(f"no physical scale for observation {key!r}; known: "
                       f"{', '.join(PHYSICAL_SCALES)}")
    compressed, centre, spread = PHYSICAL_SCALES[key]
    log_mask += [compressed] * size
    loc += [centre] * size
    scale += [spread] * size
  return (torch.tensor(log_mask), torch.tensor(loc, dtype=torch.float32),
          torch.tensor(scale, dtype=torch.float32))
