"""YAML training configs with command-line overrides (``key.sub=value``)."""

from __future__ import annotations

import pathlib

import yaml
from omegaconf import OmegaConf

CONFIG_DIR = pathlib.Path(__file__).resolve().parents[1] / "configs"
DEFAULT_CONFIG = CONFIG_DIR / "ppo_grasp.yaml"


# Sections whose keys are open: any task kwarg (reward_weights, beta, ...) may
# be added by a variant config or on the command line; the task checks them.
# So are the task kwargs of each curriculum stage (agents/training/curriculum.py).
OPEN_SECTIONS = ("env.task_kwargs",)


def _load_tree(path):
  """The config at ``path`` merged onto its ``defaults_from`` base, not yet closed."""
  path = pathlib.Path(path)
  if not path.is_file():
    raise FileNotFoundError(f"no config at {str(path)!r}")
  try:
    config = OmegaConf.load(path)
  except yaml.YAMLError as error:
    raise ValueError(f"{path}: not valid YAML, {_yaml_problem(error)}") from None
  if not OmegaConf.is_dict(config):
    raise ValueError(f"{path}: a config is a YAML mapping of sections (ppo:, env:, ...), "
                     f"this file holds a {type(config).__name__}")
  base = config.pop("defaults_from", None)
  if base is not None:
    config = OmegaConf.merge(_load_tree(path.parent / base), config)
  return config


def _yaml_problem(error):
  """The YAML parser's complaint in one line: what it found and at which line (1-based)."""
  mark = getattr(error, "problem_mark", None)
  problem = getattr(error, "problem", None) or str(error).splitlines()[0]
  where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
  return f"{where}{problem}"


def load_config(path=DEFAULT_CONFIG, overrides=()):
  """The config at ``path`` (a variant may name its base with ``defaults_from``)
  with dotted overrides applied in order (``ppo.lr=1e-4``; list items by
  index, ``curriculum.0.until_frames=240000``); unknown override keys raise a
  ValueError, except under :data:`OPEN_SECTIONS` and in curriculum stages."""
  config = _load_tree(path)
  OmegaConf.set_struct(config, True)
  _open_sections(config)
  for override in overrides:
    if "=" not in override:
      raise ValueError(f"bad override {override!r}: write key=value")
    key, raw = override.split("=", 1)
    try:
      value = OmegaConf.from_dotlist([f"value={raw}"])["value"]
      old = OmegaConf.select(config, key)
      OmegaConf.update(config, key, value, merge=True)
    except Exception as error:  # omegaconf raises its own ConfigKeyError and friends
      raise ValueError(f"bad override {override!r}: {str(error).splitlines()[0]}") from None
    _check_type(key, old, OmegaConf.select(config, key))
    _open_sections(config)  # stages an override just wrote are open too
  return config


def _open_sections(config):
  for section in OPEN_SECTIONS:
    node = OmegaConf.select(config, section)
    if node is not None:
      OmegaConf.set_struct(node, False)
  for stage in config.get("curriculum") or ():
    if OmegaConf.is_dict(stage):
      OmegaConf.set_struct(stage, False)


def _kind(value):
  if isinstance(value, bool):
    return "a boolean (true or false)"
  if isinstance(value, (int, float)):
    return "a number"
  if isinstance(value, str):
    return "a string"
  return None


def _check_type(key, old, new):
  """An override keeps the kind of value the config had (a number stays a number)."""
  expected = _kind(old)
  if old is None or expected is None or expected == "a string":
    return
  if _kind(new) != expected:
    raise ValueError(f"bad override {key}={new!r}: {key} takes {expected} (the config has {old!r})")
