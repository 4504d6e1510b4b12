"""Latency: what the policy sees, or what the robot does, some control steps late.

A :class:`DelayLine` holds the last values pushed into it and gives back the
one pushed ``delay`` pushes ago. The task keeps one for the policy's state
(observation latency: the policy acts on the state of ``delay`` control steps
ago) and one for the action (action latency: the robot carries out the
command of ``delay`` control steps ago). Both are drawn per episode as
randomisation factors (:mod:`graspsuite.tasks.randomization`), in whole
control steps of 0.02 s.

At an episode's start nothing older exists. The observation line then gives
the episode's first state until the delay has passed (a sensor that has
reported once); the action line gives its ``initial`` value, the neutral
action (no hand motion, no finger torque), until the first command arrives.
"""

from __future__ import annotations

import numpy as np

# The longest delay a line holds, in control steps (0.2 s at 50 Hz: well past
# the 0-60 ms of the robustness sweep).
MAX_DELAY_STEPS = 10


class DelayLine:
  """The last ``MAX_DELAY_STEPS + 1`` values of size ``size``; :meth:`push`
  returns the value pushed ``delay`` pushes before it.

  Args:
    size: the length of each value.
    initial: what :meth:`push` returns before ``delay`` values were pushed in
      this episode; None: the episode's first value (a line that fills with
      its first push).
  """

  def __init__(self, size, initial=None):
    self._values = np.zeros((MAX_DELAY_STEPS + 1, int(size)))
    self._initial = None if initial is None else np.asarray(initial, dtype=float)
    self._delay = 0
    self._count = 0

  @property
  def delay(self):
    return self._delay

  def reset(self, delay):
    """A new episode whose values come ``delay`` pushes late (0: at once)."""
    if int(delay) != delay or not 0 <= delay <= MAX_DELAY_STEPS:
      raise ValueError(f"a delay must be a whole number of steps in [0, {MAX_DELAY_STEPS}], "
                       f"got {delay}")
    self._delay = int(delay)
    self._count = 0

  def push(self, value):
    """Stores ``value``; the value pushed ``delay`` pushes ago (a copy)."""
    value = np.asarray(value, dtype=float)
    slots = len(self._values)
    self._values[self._count % slots] = value
    self._count += 1
    back = self._count - 1 - self._delay
    if back < 0:  # younger than the delay: slot 0 holds the episode's first value
      return (self._values[0] if self._initial is None else self._initial).copy()
    return self._values[back % slots].copy()
