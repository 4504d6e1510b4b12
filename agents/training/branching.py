"""A run that starts where another run's stages end, when both share them.

A recipe variant that changes only its later stages (the arm's objects, the
last stage's reward) trains its earlier stages exactly as the recipe did:
the same config, seeded the same, so the same iterations bit for bit. A
run keeps its state at the end of every stage but the last
(``stages/<k>_<name>.pt``, :func:`stage_end_path`); :func:`branch` starts a
new run from the last such state that the two configs share. The new run
then goes on as ``agents.train --resume`` does, and since every stage starts
a fresh collector seeded by the iteration count, its iterations are those
the variant would train from scratch (``tests/test_branching.py``).

Two stages are the same when their ends and configs are equal but for the
fields that do not change what trains: ``logging`` and
``collector.total_frames``; a task kwarg written out at its default equals
one left out, and so does a reward weight written out at the paper's value
(and a null ``collector.seed``, ``network.critic_hidden`` or
``ppo.lr_final``, a run's written before the field).
A stage that chooses snapshots (``selection.every``) is never shared: its
selections belong to its run.
"""

from __future__ import annotations

import csv
import dataclasses
import pathlib
import re

from omegaconf import OmegaConf

from agents.training.checkpoint import load_checkpoint, save_checkpoint
from agents.training.config import load_config
from agents.training.curriculum import stages
from agents.training.log import COLUMNS, read_progress
from graspsuite.suite import task_kwarg_defaults
from graspsuite.tasks.rewards import RewardWeights

STAGES_FOLDER = "stages"
CONFIG_NAME = "config.yaml"
_IGNORED = ("logging", "selection")  # selection: shared stages choose nothing (every 0)
# Fields whose null means what leaving them out means (the run's seed, the
# actor's layers, a constant step size): a run written before the field
# existed lacks it.
_NULL_AS_ABSENT = (("collector", "seed"), ("network", "critic_hidden"), ("ppo", "lr_final"))


def stage_end_path(run, index, name):
  """Where ``run`` keeps its state at the end of its stage ``index`` (``name``)."""
  safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
  return pathlib.Path(run) / STAGES_FOLDER / f"{index:02d}_{safe}.pt"


def _what_trains(stage, ignored=_IGNORED):
  settings = OmegaConf.to_container(stage.config)
  for key in ignored:
    settings.pop(key, None)
  settings["collector"].pop("total_frames", None)
  for section, key in _NULL_AS_ABSENT:
    fields = settings.get(section, {})
    if fields.get(key) is None:
      fields.pop(key, None)
  # A task kwarg written out at its default is the one left out.
  task_kwargs = {**task_kwarg_defaults(), **settings["env"]["task_kwargs"]}
  # A weight written out at the paper's value is the one left out.
  task_kwargs["reward_weights"] = dataclasses.asdict(
      RewardWeights.from_mapping(task_kwargs["reward_weights"]))
  settings["env"]["task_kwargs"] = task_kwargs
  return stage.end, settings


def shared_stages(base_config, config):
  """How many leading stages of ``config`` train as ``base_config``'s do
  (ends and configs equal, see the module docstring); never all of
  ``config``'s, which would leave nothing to train."""
  base, mine = stages(base_config), stages(config)
  count = 0
  for theirs, ours in zip(base[:-1], mine[:-1]):
    if any(int(OmegaConf.select(s.config, "selection.every") or 0) > 0 for s in (theirs, ours)):
      break
    if _what_trains(theirs) != _what_trains(ours):
      break
    count += 1
  return count


def first_difference(base_config, config):
  """The name of the first stage in which ``config`` trains or selects
  otherwise than ``base_config`` (its end, or any field but ``logging`` and
  ``collector.total_frames``; the last stage may end later: a run trained
  on), or of the first stage one of them lacks; None where the two make the
  same run."""
  base, mine = stages(base_config), stages(config)
  for index, (theirs, ours) in enumerate(zip(base, mine)):
    (end_a, a), (end_b, b) = (_what_trains(s, ("logging",)) for s in (theirs, ours))
    if a != b or (end_a != end_b and index < len(base) - 1):
      return ours.name
  if len(base) != len(mine):
    return (mine[len(base)] if len(mine) > len(base) else base[len(mine)]).name
  return None


def branch(base_run, config):
  """Starts ``config``'s run (``logging.output_dir``, which must hold no run
  yet) at the end of the last stage it shares with the run in ``base_run``
  (its ``config.yaml`` and kept stage ends): that state becomes the new run's
  checkpoint and the base's progress rows up to it its first rows. Returns
  {"base", "stage", "iteration", "frames", "prefix_seconds"} (the base's
  collection and update seconds of those iterations), or None where no stage
  is shared. Where the base did not keep the last shared stage's end, it
  starts at the latest shared end it kept. Then ``train(config,
  resume=True)`` goes on from there."""
  base_run, run = pathlib.Path(base_run), pathlib.Path(config.logging.output_dir)
  if not (base_run / CONFIG_NAME).is_file():
    raise FileNotFoundError(f"{base_run} holds no run to branch from (no {CONFIG_NAME})")
  if (run / "checkpoint.pt").exists() or (run / "progress.csv").exists():
    raise FileExistsError(f"{run} already holds a run: branch only into a new folder")
  base_config = load_config(base_run / CONFIG_NAME)
  count = shared_stages(base_config, config)
  if count == 0:
    return None
  shared = stages(config)[:count]
  kept = [k for k in range(count) if stage_end_path(base_run, k, shared[k].name).is_file()]
  if not kept:
    raise FileNotFoundError(
        f"{base_run} shares its stages up to {shared[-1].name!r} with this config but kept "
        f"none of their ends ({stage_end_path(base_run, count - 1, shared[-1].name)}; a run "
        f"trained before runs kept them has none): train from scratch")
  stage = shared[kept[-1]]  # the latest shared end the base kept
  path = stage_end_path(base_run, kept[-1], stage.name)
  state = load_checkpoint(path)
  if state["frames"] != stage.end:
    raise ValueError(f"{path} holds frame {state['frames']}, not the end of {stage.name!r} "
                     f"({stage.end})")
  rows = [row for row in read_progress(base_run / "progress.csv")
          if int(row["iteration"]) <= state["iteration"]]
  run.mkdir(parents=True, exist_ok=True)
  with (run / "progress.csv").open("w", newline="") as handle:
    writer = csv.DictWriter(handle, fieldnames=COLUMNS)
    writer.writeheader()
    writer.writerows(rows)
  for index in kept:  # the ends up to there, as the base kept them
    save_checkpoint(stage_end_path(run, index, shared[index].name),
                    load_checkpoint(stage_end_path(base_run, index, shared[index].name)))
  save_checkpoint(run / "checkpoint.pt", state)
  prefix = sum(float(row["collect_seconds"]) + float(row["update_seconds"]) for row in rows)
  return {"base": str(base_run), "stage": stage.name, "iteration": int(state["iteration"]),
          "frames": int(state["frames"]), "prefix_seconds": prefix}
