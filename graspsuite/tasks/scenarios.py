"""The paper's scenarios and evaluation tests, as data.

Rows of Table I (static, dynamic 5 N / 8 N, close-finger re-grasp, shallow
re-grasp, dynamic re-grasp), the training distribution, and the full
lift-and-shake protocol. :class:`~graspsuite.tasks.grasp.GraspTask` reads a
:class:`Scenario`; :mod:`graspsuite.suite` registers one task per scenario.
"""

from __future__ import annotations

import dataclasses

# Initial states.
RANDOM_PLACEMENT = "random"  # object anywhere in the workspace, hand at home, fingers open
CLOSE_FINGER = "close_finger"  # paper's "potential collision": fingers closed, object just in front
SHALLOW = "shallow"  # paper's "unreliable grasp points": object caught between the fingertips
TRAINING_MIX = "training_mix"  # random with probability beta, else one of the two special states
INITIAL_STATES = (RANDOM_PLACEMENT, CLOSE_FINGER, SHALLOW, TRAINING_MIX)

# Disturbances during the grasp phase.
NO_DISTURBANCE = "none"
TRAINING_PUSH = "training_push"  # one lateral push per episode, random start in the first half
INITIAL_PUSH = "initial_push"  # a push in a random horizontal direction at t = 0
MOVE_OUT = "move_out"  # the object is pushed out of the hand as the fingers reach it
DISTURBANCES = (NO_DISTURBANCE, TRAINING_PUSH, INITIAL_PUSH, MOVE_OUT)

# When the dynamic rows' push (``initial_push``) acts. "start" pushes at
# t = 0, while the hand is at home: the paper's dynamic grasp test ("the
# object will start moving at the beginning of the trial"), the default;
# "training" draws the start as the training pushes do ("at any time in the
# first half" of the 8 s path), so a push may find the cube already in the
# hand.
PUSH_AT_START = "start"
PUSH_AS_TRAINING = "training"
PUSH_TIMES = (PUSH_AT_START, PUSH_AS_TRAINING)

# Evaluation tests after the grasp phase (section Evaluation Metrics).
TEST_NONE = "none"
TEST_LIFT = "lift"
TEST_SHAKE_12 = "shake_12"
TEST_SHAKE_15 = "shake_15"
TEST_LIFT_AND_SHAKE = "lift_and_shake"  # lift, then 12 N, then 15 N, one after the other
TESTS = (TEST_NONE, TEST_LIFT, TEST_SHAKE_12, TEST_SHAKE_15, TEST_LIFT_AND_SHAKE)

# Disturbance magnitudes and timing.
PUSH_DURATION = 0.3  # s (paper)
# Training pushes: uniform in [2, 8] N along one of the four lateral world
# directions. The range brackets the two evaluated magnitudes (5 N and 8 N);
# a push below the cube's 4.5 N of floor friction leaves it standing (about a
# third of the episodes: the hand meets a cube at rest).
TRAINING_PUSH_RANGE = (2.0, 8.0)  # N
# Dynamic re-grasp: when a hand key point (a fingertip or the palm centre)
# first comes within 4 cm of the object's key points (the hand is about to
# close on it), a 7 N push for 0.3 s in a random horizontal direction within
# 60 deg of the palm normal slides the 0.926 kg cube about 0.18 m at up to
# 0.8 m/s, out of the hand (docs/tasks.md; the paper gives no force).
MOVE_OUT_TRIGGER_DISTANCE = 0.04  # m
MOVE_OUT_FORCE = 7.0  # N
MOVE_OUT_HALF_ANGLE = 1.047  # rad (60 deg)
MOVE_OUT_EARLIEST = 0.2  # s: not before the policy has had time to move
# Shake tests: after the lift, ten pushes of 12 N (or 15 N), one at the start
# of every second of the 10 s hold, each 0.3 s long, in a direction drawn
# uniformly on the sphere.
SHAKE_PERIOD = 1.0  # s


@dataclasses.dataclass(frozen=True)
class Scenario:
  """One evaluation row or the training distribution.

  Attributes:
    name: the task name in the suite.
    initial_state: one of :data:`INITIAL_STATES`.
    disturbance: one of :data:`DISTURBANCES`.
    push_force: magnitude of an ``initial_push``, N.
    default_test: the test run after the grasp phase unless a task kwarg
      chooses another.
    recovery_from: where a re-grasp row's failure event happens: "start" (the
      special initial states), "move_out" (the push), or None (no re-grasp row).
  """
  name: str
  initial_state: str = RANDOM_PLACEMENT
  disturbance: str = NO_DISTURBANCE
  push_force: float = 0.0
  default_test: str = TEST_NONE
  recovery_from: str | None = None

  def __post_init__(self):
    for value, allowed, what in ((self.initial_state, INITIAL_STATES, "initial_state"),
                                 (self.disturbance, DISTURBANCES, "disturbance"),
                                 (self.default_test, TESTS, "test")):
      if value not in allowed:
        raise ValueError(f"unknown {what} {value!r}; valid: {', '.join(allowed)}")


SCENARIOS = {
    scenario.name: scenario for scenario in (
        Scenario("train", TRAINING_MIX, TRAINING_PUSH),
        Scenario("static"),
        Scenario("dynamic_5n", disturbance=INITIAL_PUSH, push_force=5.0),
        Scenario("dynamic_8n", disturbance=INITIAL_PUSH, push_force=8.0),
        Scenario("close_finger_regrasp", CLOSE_FINGER, recovery_from="start"),
        Scenario("shallow_regrasp", SHALLOW, recovery_from="start"),
        Scenario("dynamic_regrasp", disturbance=MOVE_OUT, recovery_from="move_out"),
        Scenario("lift_and_shake", default_test=TEST_LIFT_AND_SHAKE),
    )
}

# The rows of the paper's Table I, in its order.
TABLE_I_ROWS = ("static", "dynamic_5n", "dynamic_8n", "close_finger_regrasp", "shallow_regrasp",
                "dynamic_regrasp")
