"""Stages of a training run: task kwargs that change with the frame count.

A config's ``curriculum`` lists stages, each ``{until_frames: N, task_kwargs:
{...}}``: until the run has collected N frames its environments take the
stage's task kwargs merged onto ``env.task_kwargs``; after the last stage,
``env.task_kwargs`` alone. For example the contact-first recipe
(the default, agents/configs/ppo_grasp.yaml) weighs p_objVel -2 for the
first 480 k frames and -10 after::

    curriculum:
      - until_frames: 480000
        task_kwargs: {reward_weights: {obj_vel: -2.0}}

Each stage gets a fresh collector, seeded as a resumed run's is, so a staged
run is the same run as its stages trained one after another with ``--resume``.
"""

from __future__ import annotations

from omegaconf import OmegaConf

STAGE_KEYS = ("until_frames", "task_kwargs")


def stages(config, total_frames=None):
  """[(end_frames, task_kwargs)] of the run, in order; the last ends at
  ``total_frames`` (default ``collector.total_frames``) with
  ``env.task_kwargs``. Raises a ValueError for a malformed curriculum."""
  total = int(config.collector.total_frames) if total_frames is None else total_frames
  base = config.env.task_kwargs
  result, previous = [], 0
  for k, stage in enumerate(config.get("curriculum") or ()):
    if not OmegaConf.is_dict(stage) or "until_frames" not in stage:
      raise ValueError(f"curriculum[{k}] must be a mapping with until_frames (and task_kwargs)")
    unknown = sorted(set(stage.keys()) - set(STAGE_KEYS))
    if unknown:
      raise ValueError(f"curriculum[{k}] has unknown keys {unknown}; valid: {', '.join(STAGE_KEYS)}")
    end = stage.until_frames
    if isinstance(end, bool) or not isinstance(end, int) or end <= previous:
      raise ValueError(f"curriculum[{k}].until_frames must be an integer above {previous}, "
                       f"got {end!r}")
    kwargs = OmegaConf.merge(base, stage.get("task_kwargs") or {})
    result.append((min(end, total), OmegaConf.to_container(kwargs)))
    previous = end
    if end >= total:
      return result
  result.append((total, OmegaConf.to_container(base)))
  return result

