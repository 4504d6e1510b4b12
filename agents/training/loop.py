"""PPO as the paper trains it (Algorithm 1): TorchRL's GAE, ClipPPOLoss's
losses, and the collectors of :mod:`agents.training.collectors`.

``train(config)`` collects a batch with the current stochastic policy,
estimates advantages with GAE, then runs several epochs of clipped-objective
updates of the actor and squared-error updates of the critic on shuffled
minibatches: by default with the compiled update
(:mod:`agents.training.compiled_update`), or ClipPPOLoss itself
(``ppo.loss=torchrl``), which trains to the same weights within float32
round-off. Every ``checkpoint_every`` iterations (and at the end) the run is
checkpointed atomically; ``resume=True`` continues from the last checkpoint
with the same iteration count, optimiser state and normaliser statistics.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm import tqdm

from agents.training.agent import build_agent, check_same_networks
from agents.training.branching import stage_end_path
from agents.training.checkpoint import load_checkpoint, save_checkpoint
from agents.training.collectors import backend_kwargs, make_collector, training_props
from agents.training.compiled_update import CompiledUpdate
from agents.training.curriculum import stages, task_kwargs_of
from agents.training.episode_tracker import COLUMNS as TRACKER_COLUMNS, EpisodeTracker
from agents.training.lean_collector import CollectorError
from agents.training.log import PartSecondsLog, TrainingLog, plot_learning_curve, weight_stages
from agents.training.networks import collect_normalizer_statistics
from agents.training.observation_scales import physical_statistics
from agents.training.ppo_loss import LeanClipPPOLoss
from agents.training.selection import Selection, check_selection, evaluate_snapshot
from agents.training.torchrl_env import make_grasp_env
from graspsuite.tasks.rewards import TERM_NAMES

CHECKPOINT_NAME = "checkpoint.pt"
# ppo.loss: "compiled" (agents.training.compiled_update: the update's epochs
# with closed-form gradients in one numba call, the default) or "torchrl"
# (ClipPPOLoss on tensordicts through a replay buffer, the reference): the
# same losses, gradients and minibatches (tests/test_analytic_update.py,
# tests/test_compiled_update.py).
LOSS_KINDS = ("compiled", "torchrl")
NORMALIZATION_KINDS = ("physical", "random_steps")


def _torchrl_update(loss_module, optimizer, buffer, data, epochs, updates_per_epoch, max_grad_norm):
  """Epochs of ClipPPOLoss updates on minibatches drawn without replacement
  from a replay buffer; [[objective, critic, entropy]] per minibatch."""
  buffer.empty()
  buffer.extend(data)
  losses = []
  for _ in range(epochs):
    for _ in range(updates_per_epoch):
      loss = loss_module(buffer.sample())
      entropy = loss.get("loss_entropy", torch.zeros(()))
      total = loss["loss_objective"] + loss["loss_critic"] + entropy
      optimizer.zero_grad()
      total.backward()
      torch.nn.utils.clip_grad_norm_(loss_module.parameters(), max_grad_norm)
      optimizer.step()
      losses.append([loss["loss_objective"].item(), loss["loss_critic"].item(), entropy.item()])
  return losses


def _progress_row(iteration, frames, batch_frames, collect_seconds, update_seconds, losses,
                  finished):
  """One row of progress.csv: counters, timing, mean losses and, when
  episodes ended in the batch, their mean return, length and reward terms."""
  row = {"iteration": iteration, "frames": frames,
         "fps": round(batch_frames / (collect_seconds + update_seconds), 1),
         "collect_seconds": round(collect_seconds, 3), "update_seconds": round(update_seconds, 3)}
  mean_losses = np.mean(losses, axis=0)
  row.update(loss_objective=mean_losses[0], loss_critic=mean_losses[1], loss_entropy=mean_losses[2])
  if finished is None:
    row.update(episodes=0, physics_errors=0)
    return row
  column = {name: finished[:, k] for k, name in enumerate(TRACKER_COLUMNS)}
  row.update(episodes=len(finished), physics_errors=int(column["physics_error"].sum().item()),
             episode_return=column["return"].mean().item(),
             episode_length=column["length"].mean().item(),
             success_rate=column["stable_grasp"].mean().item())
  for name in TERM_NAMES:
    row[f"term_{name}"] = column[name].mean().item()
  return row


class _Update:
  """A stage's update: its loss module, GAE and (for ``ppo.loss=torchrl``) the
  replay buffer, over the run's actor and critic. ``torchrl_loss``: the
  ClipPPOLoss of the run's first stage, whose parameters the optimiser holds."""

  def __init__(self, ppo, actor, critic, batch, torchrl_loss=None):
    self.ppo = ppo
    self.kind = ppo.get("loss", "compiled")
    if self.kind not in LOSS_KINDS:
      raise ValueError(f"unknown ppo.loss {self.kind!r}; valid: {', '.join(LOSS_KINDS)}")
    common = dict(clip_epsilon=float(ppo.clip_epsilon), entropy_coeff=float(ppo.entropy_coeff),
                  critic_coeff=float(ppo.critic_coeff),
                  normalize_advantage=bool(ppo.normalize_advantage))
    self.compiled, self.buffer = None, None
    if self.kind == "compiled":  # ClipPPOLoss's losses, gradients in closed form
      self.loss_module = LeanClipPPOLoss(actor, critic, **common)
      self.compiled = CompiledUpdate(self.loss_module)
    else:
      self.loss_module = torchrl_loss or ClipPPOLoss(
          actor, critic, entropy_bonus=common["entropy_coeff"] > 0, loss_critic_type="l2",
          **common)
      self.buffer = ReplayBuffer(storage=LazyTensorStorage(batch),
                                 sampler=SamplerWithoutReplacement(),
                                 batch_size=int(ppo.minibatch_size))
    self.advantage = GAE(gamma=float(ppo.gamma), lmbda=float(ppo.lmbda), value_network=critic,
                         average_gae=False)
    self.updates_per_epoch = max(batch // int(ppo.minibatch_size), 1)

  def __call__(self, optimizer, data):
    ppo = self.ppo
    # The critic learns scaled returns; the logs keep the task's reward.
    data["next", "reward"] = data["next", "reward"] * float(ppo.reward_scale)
    with torch.no_grad():
      self.advantage(data)
    if self.compiled is not None:
      return self.compiled.run(optimizer, data.reshape(-1), int(ppo.epochs),
                               int(ppo.minibatch_size), float(ppo.max_grad_norm))
    return _torchrl_update(self.loss_module, optimizer, self.buffer, data.reshape(-1),
                           int(ppo.epochs), self.updates_per_epoch, float(ppo.max_grad_norm))


# The fields of ppo.loss=torchrl's loss module, which its optimiser is bound
# to: a stage may not change them (the compiled update's may).
_TORCHRL_FIXED = ("loss", "clip_epsilon", "entropy_coeff", "critic_coeff", "normalize_advantage")


def _check_stages(config, run_stages, probe_env):
  """Every stage's settings, checked before any work."""
  base_kwargs = OmegaConf.to_container(config.env.task_kwargs)
  for stage in run_stages:
    stage_config = stage.config
    training_props(stage_config)
    if stage_config.get("selection") is not None:
      check_selection(stage_config.selection)
    kwargs = task_kwargs_of(stage)
    stage_env = (probe_env if kwargs == base_kwargs and stage_config.env.task == config.env.task
                 else make_grasp_env(stage_config.env.task, task_kwargs=kwargs))
    if (backend_kwargs(stage_config)["backend"] == "batched"
        and stage_env.composer_env.substep_hooks_needed):
      raise ValueError("env.backend=batched cannot step worlds that act between physics substeps "
                       "(breakaway): set env.backend=composer")
    if stage_env.observation_spec["observation"].shape != probe_env.observation_spec[
        "observation"].shape:
      raise ValueError(f"stage {stage.name!r} observes another state than the run's networks take")
    first = run_stages[0].config.ppo
    if first.get("loss", "compiled") == "torchrl":
      changed = [key for key in _TORCHRL_FIXED if stage_config.ppo.get(key) != first.get(key)]
      if changed:
        raise ValueError(f"stage {stage.name!r} changes ppo.{', ppo.'.join(changed)}, which "
                         f"ppo.loss=torchrl's loss module fixes for the whole run")
    elif stage_config.ppo.get("loss", "compiled") != first.get("loss", "compiled"):
      raise ValueError(f"stage {stage.name!r} changes ppo.loss: one update for the whole run")
    final = stage_config.ppo.get("lr_final")
    if final is not None and (isinstance(final, bool) or not isinstance(final, (int, float))
                              or final < 0):
      raise ValueError(f"stage {stage.name!r}: ppo.lr_final must be null or a step size of 0 "
                       f"or more, got {final!r}")
    every = int(OmegaConf.select(stage_config, "selection.every") or 0)
    if every and every % int(stage_config.logging.checkpoint_every):
      raise ValueError("selection.every must be a multiple of logging.checkpoint_every "
                       "(a selection evaluates a checkpointed policy)")


def step_size(ppo, start, end, frames):
  """The step size of the update that follows ``frames`` collected, in a
  stage that trains from ``start`` to ``end`` frames: ``ppo.lr``, or, with
  ``ppo.lr_final`` set, the point at ``frames`` on the line from ``lr`` at the
  stage's start to ``lr_final`` at its end (a function of the frames alone,
  so that a resumed run steps as the one that was not stopped)."""
  lr, final = float(ppo.lr), ppo.get("lr_final")
  if final is None:
    return lr
  share = min(max((frames - start) / (end - start), 0.0), 1.0)
  return lr + (float(final) - lr) * share


def collector_seed(config, stage_config):
  """The seed of a stage's collectors: its ``collector.seed``, where set, else
  the run's ``seed``. A stage with a seed of its own collects other episodes
  and sampling noise from the same weights: another draw of the stage."""
  seed = OmegaConf.select(stage_config, "collector.seed")
  return int(config.seed if seed is None else seed)


def _segments(stage, iteration, frames, batch, restart_every):
  """Frames for the next collector of ``stage`` from ``iteration`` (``frames``
  collected): to the stage's end, or to the next multiple of
  ``restart_every`` iterations (0: the stage's end)."""
  left = stage.end - frames
  if restart_every > 0:
    left = min(left, (restart_every - iteration % restart_every) * batch)
  return left


def train(config, resume=False, progress=True):
  """Runs PPO as configured; returns a summary dict. See agents/configs/ppo_grasp.yaml.

  Each stage of the config's curriculum (:mod:`agents.training.curriculum`)
  trains with its own fields; a fresh collector starts at each stage and every
  ``collector.restart_every`` iterations (seeded by the iteration count), with
  a checkpoint there, so that a run resumed from such a checkpoint repeats the
  iterations of the run that was not stopped, bit for bit. With
  ``selection.every`` a stage evaluates its checkpoints on selection seeds
  and keeps the best as best.pt (:mod:`agents.training.selection`)."""
  out = pathlib.Path(config.logging.output_dir)
  out.mkdir(parents=True, exist_ok=True)
  torch.manual_seed(int(config.seed))
  torch.set_num_threads(int(config.torch_threads))
  run_stages = stages(config)
  probe_env = make_grasp_env(config.env.task, seed=int(config.seed),
                             task_kwargs=OmegaConf.to_container(config.env.task_kwargs))
  _check_stages(config, run_stages, probe_env)
  actor, critic, normalizer = build_agent(config, probe_env)
  first_batch = int(run_stages[0].config.collector.frames_per_batch)
  update = _Update(run_stages[0].config.ppo, actor, critic, first_batch)
  # fused: one kernel for all parameters instead of a loop over them (the
  # same update rule; per-tensor overhead dominates at this network size).
  optimizer = torch.optim.Adam(update.loss_module.parameters(), lr=float(config.ppo.lr),
                               fused=True)
  iteration, frames = 0, 0
  checkpoint_path = out / CHECKPOINT_NAME
  if resume and checkpoint_path.exists():
    state = load_checkpoint(checkpoint_path)
    check_same_networks(config, state, checkpoint_path)
    actor.load_state_dict(state["actor"])
    critic.load_state_dict(state["critic"])
    optimizer.load_state_dict(state["optimizer"])
    torch.set_rng_state(state["torch_rng"])
    iteration, frames = state["iteration"], state["frames"]
  elif config.get("init_from"):
    # Fine-tuning: a new run (its own iterations, frames, optimiser) that
    # starts from another run's actor, critic and normaliser.
    state = load_checkpoint(config.init_from)
    check_same_networks(config, state, config.init_from)
    actor.load_state_dict(state["actor"])
    critic.load_state_dict(state["critic"])
  else:
    kind = config.normalization.kind
    if kind not in NORMALIZATION_KINDS:
      raise ValueError(f"unknown normalization kind {kind!r}; valid: "
                       f"{', '.join(NORMALIZATION_KINDS)}")
    if kind == "physical":
      normalizer.set_physical_scales(*physical_statistics())
    else:
      observations = collect_normalizer_statistics(probe_env, int(config.normalization.init_steps),
                                                   seed=int(config.seed))
      normalizer.set_statistics(observations)
  summary = {"iterations": iteration, "frames": frames, "checkpoint": str(checkpoint_path)}
  selection = Selection(out)
  selection.forget_after(iteration)
  if all(stage.end <= frames for stage in run_stages):
    return summary
  log = TrainingLog(out, tensorboard=bool(config.logging.tensorboard),
                    resume_iteration=iteration if resume else None)
  part_log = (PartSecondsLog(out, resume_iteration=iteration if resume else None)
              if OmegaConf.select(config, "logging.part_seconds", default=False) else None)

  def checkpoint(path=None):
    save_checkpoint(path or checkpoint_path, {
        "actor": actor.state_dict(), "critic": critic.state_dict(),
        "optimizer": optimizer.state_dict(), "torch_rng": torch.get_rng_state(),
        "iteration": iteration, "frames": frames, "config": OmegaConf.to_container(config)})

  def keep_stage_end(index, stage):
    """The state at the end of a stage that another follows, kept for
    branching (:mod:`agents.training.branching`)."""
    path = stage_end_path(out, index, stage.name)
    if not path.exists():
      checkpoint(path)

  def select(stage):
    """Evaluates the checkpoint just written on the selection seeds. It
    leaves torch's generator as it found it (loading the policy draws from
    it), so that a run resumed after a selection trains as the one that
    was not stopped."""
    start = time.perf_counter()
    snapshot = out / "snapshots" / f"iteration_{iteration:05d}.pt"
    if not snapshot.exists():
      checkpoint(snapshot)
    rng = torch.get_rng_state()
    try:
      result = evaluate_snapshot(snapshot, stage.config.selection,
                                 out / "selection" / f"iteration_{iteration:05d}")
    finally:
      torch.set_rng_state(rng)
    row = selection.record(result, snapshot, iteration, frames, stage.name,
                           time.perf_counter() - start, str(stage.config.selection.criterion))
    bar.write(f"selection at iteration {iteration}: mean lift {row['mean_lift']}, "
              f"recovery {row['mean_recovery']} s{' (best so far)' if row['best'] == '1' else ''}")

  def selects_at(stage, at):
    every = int(OmegaConf.select(stage.config, "selection.every") or 0)
    return every > 0 and at % every == 0 and not any(
        int(row["iteration"]) == at for row in selection.rows)

  bar = tqdm(total=int(config.collector.total_frames), initial=frames, unit="frames",
             disable=not progress, dynamic_ncols=True)
  between_iterations = True  # the weights, counters and log agree (safe to checkpoint)
  collector = None
  try:
    for index, stage in enumerate(run_stages):
      if stage.end <= frames:  # done before a resume, or by a collector's last whole batch
        if stage.end == frames and index < len(run_stages) - 1:
          keep_stage_end(index, stage)  # a stop that fell between its end and its record
        continue
      stage_config = stage.config
      if iteration and selects_at(stage, iteration):  # a selection a stop cut short
        select(stage)
      update = _Update(stage_config.ppo, actor, critic,
                       int(stage_config.collector.frames_per_batch),
                       torchrl_loss=update.loss_module if update.kind == "torchrl" else None)
      for group in optimizer.param_groups:  # the optimiser's state carries over
        group["lr"] = float(stage_config.ppo.lr)
      restart_every = int(stage_config.collector.get("restart_every") or 0)
      batch = int(stage_config.collector.frames_per_batch)
      stage_start = run_stages[index - 1].end if index else 0
      while frames < stage.end:
        # A fresh collector per stage, per restart_every iterations and per
        # resumed run resets its worlds, seeded past the episodes already
        # drawn; no episode spans two collectors.
        collector = make_collector(stage_config, actor,
                                   _segments(stage, iteration, frames, batch, restart_every),
                                   collector_seed(config, stage_config) + 1000 * (iteration + 1))
        tracker = EpisodeTracker()
        start = time.perf_counter()
        for data in collector:
          between_iterations = False
          collect_seconds = time.perf_counter() - start
          update_start = time.perf_counter()
          finished = tracker.update(data)
          for group in optimizer.param_groups:
            group["lr"] = step_size(stage_config.ppo, stage_start, stage.end,
                                    frames + data.numel())
          losses = update(optimizer, data)
          collector.update_policy_weights_()
          update_seconds = time.perf_counter() - update_start
          iteration += 1
          frames += data.numel()
          row = _progress_row(iteration, frames, data.numel(), collect_seconds, update_seconds,
                              losses, finished)
          log.write(row)
          if part_log is not None and getattr(collector, "part_seconds", None):
            part_log.write(iteration, data.numel() // len(collector.part_seconds),
                           collector.part_seconds)
          bar.update(data.numel())
          bar.set_postfix(ret=row.get("episode_return", float("nan")), fps=row["fps"])
          between_iterations = True
          at_restart = restart_every > 0 and iteration % restart_every == 0
          if at_restart or iteration % int(stage_config.logging.checkpoint_every) == 0:
            checkpoint()
          snapshot_every = int(stage_config.logging.get("snapshot_every") or 0)
          if snapshot_every and iteration % snapshot_every == 0:  # kept, for choosing among them
            checkpoint(out / "snapshots" / f"iteration_{iteration:05d}.pt")
          if selects_at(stage, iteration):
            collector.shutdown()  # the evaluation's workers take the cores
            collector = None
            select(stage)
            break
          start = time.perf_counter()
        if collector is not None:
          collector.shutdown()
          collector = None
      if index < len(run_stages) - 1:
        keep_stage_end(index, stage)
  except (KeyboardInterrupt, CollectorError):
    # SIGINT, SIGTERM through agents.cli.stop_on_signals, or a dead collector
    # worker: keep the run resumable. Between iterations (while collecting)
    # the state is whole and is saved; in the middle of an update the last
    # checkpoint stands.
    if between_iterations:
      checkpoint()
    raise
  finally:
    bar.close()
    if collector is not None:
      collector.shutdown()
    log.close()
  checkpoint()
  try:  # each row weighed as its stage's reward was
    plot_learning_curve(log.csv_path, out / "learning_curve.png", weight_stages(run_stages))
  except (ValueError, IndexError):
    pass  # Too few finished episodes to draw.
  summary.update(iterations=iteration, frames=frames)
  if selection.best is not None:
    summary.update(best=str(selection.best_path), best_iteration=selection.best[2])
  return summary
