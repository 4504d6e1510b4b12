"""The paper's four capabilities (its Table II: Reach, Grasp, Re-grasp, Lift)
as measured rates over evaluation trials, each marked where it reaches a
threshold.

* **Reach**: the share of static trials whose palm came within
  :data:`REACH_DISTANCE` of the object's centre in the grasp phase
  (``behaviour.min_palm_distance``).
* **Grasp**: the share of static trials that held a stable grasp at some
  step of the 8 s grasp phase (``behaviour.grasped``).
* **Re-grasp**: the share of close-finger and shallow re-grasp trials that
  recovered within :data:`REGRASP_SECONDS` and passed their tests.
* **Lift**: the share of static trials that passed the lift test.

A capability is marked where its rate is at least :data:`MARK_RATE`.
"""

from __future__ import annotations

import numpy as np

# Twice the 4.1 cm from palm to centre of the grasp pose (docs/tasks.md): a
# palm this close has the object within its fingers' reach.
REACH_DISTANCE = 0.082  # m
REGRASP_SECONDS = 2.0
REGRASP_ROWS = ("close_finger_regrasp", "shallow_regrasp")
MARK_RATE = 0.5
CAPABILITIES = ("reach", "grasp", "regrasp", "lift")


def capability_rates(records):
  """{capability: rate or None} over evaluation trial records (None where the
  records hold no trial of the rows a capability reads)."""
  static = [r for r in records if r["row"] == "static" and r.get("prop") is None]
  regrasp = [r for r in records if r["row"] in REGRASP_ROWS and r.get("prop") is None]

  def share(trials, passed):
    return float(np.mean([passed(r) for r in trials])) if trials else None

  return {
      "reach": share(static, lambda r: r["behaviour"]["min_palm_distance"] <= REACH_DISTANCE),
      "grasp": share(static, lambda r: bool(r["behaviour"]["grasped"])),
      "regrasp": share(regrasp, lambda r: r["recovery_time"] is not None
                       and r["recovery_time"] <= REGRASP_SECONDS),
      "lift": share(static, lambda r: bool(r["lift"])),
  }


def marks(rates):
  """{capability: True, False or None (not measured)} of :func:`capability_rates`."""
  return {name: None if rate is None else rate >= MARK_RATE for name, rate in rates.items()}
