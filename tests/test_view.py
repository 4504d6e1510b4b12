"""The viewer entry point: no display, one line and exit 2; the policy adapter."""

import os
import subprocess
import sys

import numpy as np

from agents.evaluation.policies import ScriptedPolicy
from agents.evaluation.view import has_display, viewer_policy
from graspsuite import suite

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_without_a_display_it_says_so_and_exits_2():
  env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
  result = subprocess.run([sys.executable, "-m", "agents.view", "--task", "dynamic_regrasp",
                           "--policy", "scripted"], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120, check=False)
  assert result.returncode == 2
  lines = result.stderr.strip().splitlines()
  assert len(lines) == 1 and "no display" in lines[0]
  assert not has_display({}) and has_display({"DISPLAY": ":0"})


class _CountingPolicy(ScriptedPolicy):
  resets = 0

  def reset(self):
    self.resets += 1
    super().reset()


def test_the_viewer_policy_resets_on_each_first_step_and_acts_within_bounds():
  env = suite.load("grasp", "static", seed=0, task_kwargs={"privileged_observables": True})
  policy = _CountingPolicy()
  policy.resets = 0  # the constructor resets once
  act = viewer_policy(policy)
  timestep = env.reset()
  for _ in range(5):
    action = act(timestep)
    assert np.all(np.abs(action) <= [1, 1, 1, 2, 2, 2])
    timestep = env.step(action)
  act(env.reset())
  assert policy.resets == 2
