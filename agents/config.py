"""YAML training configs with command-line overrides (``key.sub=value``)."""

from __future__ import annotations

import pathlib

from omegaconf import OmegaConf

CONFIG_DIR = pathlib.Path(__file__).resolve().parent / "configs"
DEFAULT_CONFIG = CONFIG_DIR / "ppo_grasp.yaml"


def load_config(path=DEFAULT_CONFIG, overrides=()):
  """The config at ``path`` (a variant may name its base with ``defaults_from``)
  merged with dotted overrides; unknown override keys raise a ValueError."""
  path = pathlib.Path(path)
  if not path.is_file():
    raise FileNotFoundError(f"no config at {str(path)!r}")
  config = OmegaConf.load(path)
  base = config.pop("defaults_from", None)
  if base is not None:
    config = OmegaConf.merge(load_config(path.parent / base), config)
  OmegaConf.set_struct(config, True)
  try:
    return OmegaConf.merge(config, OmegaConf.from_dotlist(list(overrides)))
  except Exception as error:  # omegaconf raises its own ConfigKeyError
    raise ValueError(f"bad override in {list(overrides)}: {error}") from error
