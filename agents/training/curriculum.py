"""Stages of a training run: config fields that change with the frame count.

A config's ``curriculum`` lists stages. Each holds ``until_frames: N`` and
the fields that differ in it, in the config's own sections: ``env`` (the
task kwargs, the props, the backend), ``collector`` (workers, worlds, batch
size, draw), ``ppo`` (any field: the step size, the epochs, the clip range,
the loss), ``logging`` and ``selection`` (:mod:`agents.training.selection`:
which stages choose among their snapshots); ``task_kwargs: {...}`` is short for
``env: {task_kwargs: {...}}``, and ``name`` labels the stage. Until the run
has collected N frames it trains with the stage's fields merged onto the
config; after the last stage, with the config alone. For example the
default (agents/configs/ppo_grasp.yaml) weighs p_objVel -2 for the first
480 k frames::

    curriculum:
      - until_frames: 480000
        task_kwargs: {reward_weights: {obj_vel: -2.0}}

and a stage on the floating mount at a larger step size before the arm is::

      - {until_frames: 4800000, name: floating, env: {task_kwargs: {mount: floating}},
         ppo: {lr: 3.0e-4}}

What a run is made of stays across stages: the weights, the normaliser,
the optimiser's state (its step size set to the stage's ``ppo.lr``), the
iteration and frame counts. So the fields a stage cannot change are the
networks, the normalisation, the seed, ``init_from``, ``torch_threads``,
``collector.total_frames`` and ``logging.output_dir``. Each stage gets a
fresh collector (new workers where the worlds differ), seeded as a resumed
run's, so a staged run is the same run as its stages trained one after
another with ``--resume``.
"""

from __future__ import annotations

import collections

from omegaconf import OmegaConf

# The config sections a stage may change, and the fields of them it may not.
STAGE_SECTIONS = ("env", "collector", "ppo", "logging", "selection")
FIXED_FIELDS = ("collector.total_frames", "logging.output_dir")
STAGE_KEYS = ("until_frames", "name", "task_kwargs") + STAGE_SECTIONS

Stage = collections.namedtuple("Stage", "end name config")
Stage.__doc__ = """One stage: it trains until ``end`` frames with ``config`` (the whole
config, the stage's fields merged on; no ``curriculum``)."""


def task_kwargs_of(stage):
  """The stage's task kwargs as a plain dict."""
  return OmegaConf.to_container(stage.config.env.task_kwargs)


def stages(config, total_frames=None):
  """[Stage] of the run, in order; the last ends at ``total_frames``
  (default ``collector.total_frames``) with the config itself. Raises a
  ValueError for a malformed curriculum or a field a stage cannot change."""
  total = int(config.collector.total_frames) if total_frames is None else total_frames
  base = OmegaConf.masked_copy(config, [key for key in config if key != "curriculum"])
  OmegaConf.set_struct(base, True)
  result, previous = [], 0
  for k, stage in enumerate(config.get("curriculum") or ()):
    if not OmegaConf.is_dict(stage) or "until_frames" not in stage:
      raise ValueError(f"curriculum[{k}] must be a mapping with until_frames and the fields "
                       f"that change")
    unknown = sorted(set(stage.keys()) - set(STAGE_KEYS))
    if unknown:
      raise ValueError(f"curriculum[{k}] has unknown keys {unknown}; valid: "
                       f"{', '.join(STAGE_KEYS)}")
    end = stage.until_frames
    if isinstance(end, bool) or not isinstance(end, int) or end <= previous:
      raise ValueError(f"curriculum[{k}].until_frames must be an integer above {previous}, "
                       f"got {end!r}")
    result.append(Stage(min(end, total), str(stage.get("name") or f"stage {k}"),
                        _stage_config(base, stage, k)))
    previous = end
    if end >= total:
      return result
  result.append(Stage(total, "final" if result else "run", base))
  return result


def _stage_config(base, stage, index):
  """``base`` with the stage's fields merged on (a ValueError names a field
  the config does not have or one a stage cannot change)."""
  delta = {section: OmegaConf.to_container(stage[section])
           for section in STAGE_SECTIONS if stage.get(section) is not None}
  if stage.get("task_kwargs") is not None:
    env = delta.setdefault("env", {})
    env["task_kwargs"] = OmegaConf.to_container(
        OmegaConf.merge(env.get("task_kwargs") or {}, stage.task_kwargs))
  for field in FIXED_FIELDS:
    if OmegaConf.select(OmegaConf.create(delta), field) is not None:
      raise ValueError(f"curriculum[{index}] sets {field}, which a stage cannot change")
  merged = base.copy()
  OmegaConf.set_struct(merged, True)
  task_kwargs = OmegaConf.select(merged, "env.task_kwargs")
  if task_kwargs is not None:
    OmegaConf.set_struct(task_kwargs, False)  # any task kwarg, as in env.task_kwargs
  try:
    merged = OmegaConf.merge(merged, delta)
  except Exception as error:  # omegaconf's ConfigKeyError and friends
    raise ValueError(f"curriculum[{index}]: {str(error).splitlines()[0]}") from None
  return merged


def shadowed(config, overrides):
  """A warning for each dotted override (``key=value``, outside ``curriculum``)
  whose field a stage sets as well, so that the override holds only in the
  stages that leave it alone: for example ``env.props=[cube]`` on the
  default recipe, whose floating stages set their own props. Each names the
  overrides that would change the stages too."""
  messages = []
  for override in overrides:
    key, equals, value = override.partition("=")
    if key.startswith("curriculum") or not equals:
      continue
    hits = []
    for k, stage in enumerate(config.get("curriculum") or ()):
      field = _field_set(stage, key) if OmegaConf.is_dict(stage) else None
      if field is not None:
        hits.append((str(stage.get("name") or f"stage {k}"), f"curriculum.{k}.{field}"))
    if hits:
      names = ", ".join(name for name, _field in hits)
      also = " ".join(f"{field}={value}" for _name, field in hits)
      messages.append(f"{key} is also set by the curriculum's stages {names}, which keep "
                      f"their own; to change it there too, add {also}")
  return messages


def _field_set(stage, key):
  """The stage's own name for the dotted ``key`` where it sets it (or a field
  above or below it), else None; ``task_kwargs`` is short for
  ``env.task_kwargs`` and wins over it."""
  keys = [key]
  if key.startswith("env.task_kwargs."):
    keys.insert(0, key[len("env."):])
  for candidate in keys:
    parts = candidate.split(".")
    for end in range(len(parts), 0, -1):
      node = OmegaConf.select(stage, ".".join(parts[:end]), default=None)
      if node is not None:
        if end == len(parts) or not OmegaConf.is_dict(node):
          return candidate
        break  # the stage has the section but not the field
  return None
