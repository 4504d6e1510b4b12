"""Policies that act on composer observations: trained, scripted, random.

Each is a callable ``policy(observation) -> action`` (numpy, the paper's
6-vector) with a ``reset()`` called at the start of every episode, so that
evaluation and rendering treat them alike.
"""

from __future__ import annotations

import pathlib

import numpy as np
import torch

from agents.evaluation.scripted import ScriptedGrasper
from agents.training.checkpoint import CheckpointError, load_checkpoint
from agents.training.networks import DeterministicAction, build_networks
from graspsuite.tasks.grasp import flat_policy_observation
from graspsuite.tasks.grasp_world import ACTION_MAXIMUM, ACTION_MINIMUM

# The checkpoint shipped with the repository (see docs/training.md).
SHIPPED_CHECKPOINT = pathlib.Path(__file__).resolve().parents[1] / "checkpoints" / "ppo_grasp.pt"
POLICY_KINDS = ("trained", "scripted", "random")


class TrainedPolicy:
  """A PPO checkpoint's actor, acting deterministically (the tanh of the mean)."""

  def __init__(self, checkpoint=SHIPPED_CHECKPOINT):
    state = load_checkpoint(checkpoint)
    network = state["config"].get("network")
    if not isinstance(network, dict) or "module.0.module.0.loc" not in state["actor"]:
      raise CheckpointError(f"not a graspsuite checkpoint ({checkpoint}): no PPO actor and "
                            "network config in it")
    from torchrl.data import Bounded  # pylint: disable=import-outside-toplevel
    spec = Bounded(low=torch.tensor(ACTION_MINIMUM, dtype=torch.float32),
                   high=torch.tensor(ACTION_MAXIMUM, dtype=torch.float32), shape=(6,),
                   dtype=torch.float32)
    size = state["actor"]["module.0.module.0.loc"].shape[0]
    self.actor, _, _ = build_networks(size, spec, hidden=tuple(network["hidden"]),
                                      activation=network["activation"],
                                      initial_std=float(network["initial_std"]))
    try:
      self.actor.load_state_dict(state["actor"])
    except RuntimeError as error:
      raise CheckpointError(f"checkpoint {checkpoint}: its actor does not fit the network its "
                            f"config names (hidden {network['hidden']}): "
                            f"{str(error).splitlines()[0]}") from None
    self.actor.eval()
    self._act = DeterministicAction(self.actor)
    self.iteration = state["iteration"]
    self.frames = state["frames"]
    self.checkpoint = str(checkpoint)

  def reset(self):
    pass

  def __call__(self, observation):
    return self.act_flat(flat_policy_observation(observation))

  def act_flat(self, flat):
    """The action for one flat policy observation (17,), the layout
    ``flat_policy_observation`` gives (a batched world's observation row)."""
    flat = np.asarray(flat).astype(np.float32)
    return self._act(torch.from_numpy(flat)).numpy().astype(np.float64)


class ScriptedPolicy(ScriptedGrasper):
  """The privileged scripted baseline (needs ``privileged_observables=True``)."""


class RandomPolicy:
  """Uniform random actions within the action bounds."""

  def __init__(self, seed=0):
    self._rng = np.random.default_rng(seed)

  def reset(self):
    pass

  def __call__(self, observation):
    del observation  # Unused.
    return self._rng.uniform(ACTION_MINIMUM, ACTION_MAXIMUM)


def make_policy(kind="trained", checkpoint=None, seed=0):
  if kind not in POLICY_KINDS:
    raise ValueError(f"unknown policy {kind!r}; valid: {', '.join(POLICY_KINDS)}")
  if kind == "trained":
    return TrainedPolicy(checkpoint or SHIPPED_CHECKPOINT)
  if kind == "scripted":
    return ScriptedPolicy()
  return RandomPolicy(seed)
