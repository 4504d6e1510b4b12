"""The delay line behind action and observation latency."""

import numpy as np
import pytest

from graspsuite.tasks.latency import MAX_DELAY_STEPS, DelayLine


def _pushes(line, count):
  return [float(line.push([float(k)])[0]) for k in range(count)]


def test_a_line_gives_back_the_value_pushed_delay_pushes_before():
  line = DelayLine(1)
  line.reset(2)
  assert _pushes(line, 6) == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]  # the first value while younger
  line.reset(0)
  assert _pushes(line, 3) == [0.0, 1.0, 2.0]


def test_a_line_with_an_initial_value_gives_it_until_the_first_push_comes_out():
  line = DelayLine(1, initial=[-1.0])
  line.reset(3)
  assert _pushes(line, 5) == [-1.0, -1.0, -1.0, 0.0, 1.0]
  line.reset(MAX_DELAY_STEPS)  # the longest delay, over a full turn of its slots
  out = _pushes(line, 3 * (MAX_DELAY_STEPS + 1))
  assert out[:MAX_DELAY_STEPS] == [-1.0] * MAX_DELAY_STEPS
  assert out[MAX_DELAY_STEPS:] == [float(k) for k in range(len(out) - MAX_DELAY_STEPS)]


def test_a_new_episode_forgets_the_last_ones_values():
  line = DelayLine(2)
  line.reset(1)
  line.push([5.0, 5.0])
  line.push([6.0, 6.0])
  line.reset(1)
  np.testing.assert_array_equal(line.push([1.0, 2.0]), [1.0, 2.0])


@pytest.mark.parametrize("delay", [-1, 1.5, MAX_DELAY_STEPS + 1])
def test_bad_delays_are_refused(delay):
  with pytest.raises(ValueError, match="whole number of steps"):
    DelayLine(1).reset(delay)
