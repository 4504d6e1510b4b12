"""Checkpoints written atomically: a killed run never leaves a half-written file."""

from __future__ import annotations

import os
import pathlib

import torch


def save_checkpoint(path, state):
  """Writes ``state`` (a dict of tensors and plain data) to ``path`` atomically."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  tmp = path.with_name(path.name + ".tmp")
  torch.save(state, tmp)
  os.replace(tmp, path)
  return path


def load_checkpoint(path):
  path = pathlib.Path(path)
  if not path.is_file():
    raise FileNotFoundError(f"no checkpoint at {str(path)!r}")
  return torch.load(path, map_location="cpu", weights_only=False)
