"""Checkpoints: written atomically, read without running code.

A killed run never leaves a half-written file (the state goes to a temporary
file that replaces the old one in one rename). Reading uses
``torch.load(..., weights_only=True)``: tensors and plain data only, so a file
from someone else cannot run code when it is opened; a file that needs more,
or is not a checkpoint at all, raises :class:`CheckpointError` with its path.
"""

from __future__ import annotations

import os
import pathlib
import pickle

import torch

# What every graspsuite checkpoint holds (agents.training.loop writes these and more).
REQUIRED_KEYS = ("actor", "config", "iteration", "frames")


class CheckpointError(ValueError):
  """A file that is not a readable graspsuite checkpoint."""


def save_checkpoint(path, state):
  """Writes ``state`` (a dict of tensors and plain data) to ``path`` atomically."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  tmp = path.with_name(path.name + ".tmp")
  torch.save(state, tmp)
  os.replace(tmp, path)
  return path


def load_checkpoint(path):
  """The state dict saved at ``path``; tensors and plain data only."""
  path = pathlib.Path(path)
  if not path.is_file():
    raise FileNotFoundError(f"no checkpoint at {str(path)!r}")
  try:
    state = torch.load(path, map_location="cpu", weights_only=True)
  except pickle.UnpicklingError as error:
    first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    raise CheckpointError(f"not a graspsuite checkpoint ({path}): it holds more than tensors and "
                          f"plain data and is refused unopened ({first})") from None
  except (RuntimeError, EOFError, OSError, ValueError, AttributeError, TypeError) as error:
    raise CheckpointError(f"not a graspsuite checkpoint ({path}): {type(error).__name__}: "
                          f"{str(error).strip().splitlines()[0] if str(error).strip() else ''}"
                          ) from None
  if not isinstance(state, dict) or any(key not in state for key in REQUIRED_KEYS):
    found = sorted(state) if isinstance(state, dict) else type(state).__name__
    raise CheckpointError(f"not a graspsuite checkpoint ({path}): expected the keys "
                          f"{', '.join(REQUIRED_KEYS)}, found {found}")
  return state


def average_checkpoints(paths):
  """A checkpoint whose actor and critic weights are the means of those saved
  at ``paths`` (in float64, cast back); everything else (the config, the
  optimiser's state, the iteration) is the last one's. The networks must have
  the same parameters, and their observation normalisers the same fixed
  statistics: a mean of weights that read differently scaled inputs means
  nothing."""
  states = [load_checkpoint(path) for path in paths]
  if not states:
    raise ValueError("need at least one checkpoint to average")
  averaged = dict(states[-1])
  for part in ("actor", "critic"):
    if part not in averaged:
      continue
    names = set(averaged[part])
    if any(set(state.get(part, {})) != names for state in states):
      raise CheckpointError(f"the checkpoints' {part} networks differ in their parameters")
    mean = {}
    for name, last in averaged[part].items():
      values = [state[part][name] for state in states]
      if any(v.shape != last.shape for v in values):
        raise CheckpointError(f"the checkpoints' {part}.{name} differ in shape")
      if name.rsplit(".", 1)[-1] in ("loc", "scale", "log_mask"):  # the normaliser's statistics
        if any(not torch.equal(v, last) for v in values):
          raise CheckpointError(f"the checkpoints' observation normalisers differ ({part}.{name})")
        mean[name] = last
      elif last.is_floating_point():
        mean[name] = (sum(v.double() for v in values) / len(values)).to(last.dtype)
      else:
        mean[name] = last
    averaged[part] = mean
  return averaged
