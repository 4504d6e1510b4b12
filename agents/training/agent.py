"""The actor and critic of a config, fresh or from a checkpoint."""

from __future__ import annotations

from omegaconf import OmegaConf

from agents.training.checkpoint import load_checkpoint
from agents.training.networks import build_networks
from agents.training.observation_scales import physical_statistics
from agents.training.torchrl_env import make_grasp_env


def build_agent(config, env):
  """Actor, critic and normaliser for ``env`` from the config's network section."""
  return build_networks(env.observation_spec["observation"].shape[-1], env.action_spec,
                        hidden=tuple(config.network.hidden), activation=config.network.activation,
                        initial_std=float(config.network.initial_std),
                        critic_hidden=critic_hidden(config))


def critic_hidden(config):
  """The critic's hidden layers a config names (``network.critic_hidden``),
  or None where it takes the actor's."""
  layers = config.network.get("critic_hidden")
  return None if layers is None else tuple(int(n) for n in layers)


def make_agent(config, checkpoint=None):
  """(actor, critic) of the config's networks for its training task: as a
  fresh run with the default normaliser (fixed physical scales) starts them,
  or with the actor, critic and normaliser saved in ``checkpoint``."""
  probe_env = make_grasp_env(config.env.task,
                             task_kwargs=OmegaConf.to_container(config.env.task_kwargs))
  actor, critic, normalizer = build_agent(config, probe_env)
  if checkpoint is None:
    normalizer.set_physical_scales(*physical_statistics())
  else:
    state = load_checkpoint(checkpoint)
    actor.load_state_dict(state["actor"])
    critic.load_state_dict(state["critic"])
  return actor, critic


def check_same_networks(config, state, path):
  """A checkpoint's networks must be the config's: else say what differs."""
  saved = state["config"].get("network", {})
  wanted = OmegaConf.to_container(config.network)
  differs = {key: (saved.get(key), wanted[key]) for key in ("hidden", "activation")
             if saved.get(key) != wanted[key]}
  if (_critic_layers(saved) != _critic_layers(wanted)
      and (saved.get("critic_hidden"), wanted.get("critic_hidden")) != (None, None)):
    differs["critic_hidden"] = (saved.get("critic_hidden"), wanted.get("critic_hidden"))
  if differs:
    detail = "; ".join(f"network.{k}: checkpoint {a}, config {b}" for k, (a, b) in differs.items())
    raise ValueError(f"checkpoint {path} was written by another network ({detail})")


def _critic_layers(network):
  """The critic's hidden layers a saved or wanted network section builds."""
  layers = network.get("critic_hidden")
  return network.get("hidden") if layers is None else layers
