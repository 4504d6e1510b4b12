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
from agents.training.checkpoint import load_checkpoint, save_checkpoint
from agents.training.collectors import backend_kwargs, make_collector, training_props
from agents.training.compiled_update import CompiledUpdate
from agents.training.curriculum import stages
from agents.training.lean_collector import CollectorError
from agents.training.log import TrainingLog, plot_learning_curve, weight_stages
from agents.training.networks import collect_normalizer_statistics
from agents.training.observation_scales import physical_statistics
from agents.training.ppo_loss import LeanClipPPOLoss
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


class EpisodeTracker:
  """Running per-environment sums of reward and reward terms across the
  batches of one collector (a new collector resets its worlds: a new tracker)."""

  def __init__(self):
    self._sums = None

  def update(self, data):
    """Statistics of the episodes that ended in ``data`` ([..., time]): one row
    per episode of (return, length, the term sums, physics error, stable grasp)."""
    nxt = data["next"]
    reward, terms = nxt["reward"], nxt["reward_terms"]
    done, stable, physics = nxt["done"], nxt["stable_grasp"], nxt["physics_error"]
    steps = reward.shape[-2]  # [..., time, 1]: flatten workers and batched envs
    reward, terms, done, stable, physics = (x.reshape(-1, steps, x.shape[-1])
                                            for x in (reward, terms, done, stable, physics))
    envs = reward.shape[0]
    if self._sums is None or self._sums.shape[0] != envs:
      self._sums = torch.zeros(envs, 2 + len(TERM_NAMES))
    finished = []
    for t in range(steps):
      self._sums[:, 0] += reward[:, t, 0]
      self._sums[:, 1] += 1
      self._sums[:, 2:] += terms[:, t]
      for e in torch.nonzero(done[:, t, 0]).flatten().tolist():
        finished.append(torch.cat([self._sums[e], physics[e, t], stable[e, t]]))
        self._sums[e] = 0
    return torch.stack(finished) if finished else None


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
  row.update(episodes=len(finished), physics_errors=int(finished[:, -2].sum().item()),
             episode_return=finished[:, 0].mean().item(), episode_length=finished[:, 1].mean().item(),
             success_rate=finished[:, -1].mean().item())
  for k, name in enumerate(TERM_NAMES):
    row[f"term_{name}"] = finished[:, 2 + k].mean().item()
  return row


def train(config, resume=False, progress=True):
  """Runs PPO as configured; returns a summary dict. See agents/configs/ppo_grasp.yaml."""
  out = pathlib.Path(config.logging.output_dir)
  out.mkdir(parents=True, exist_ok=True)
  torch.manual_seed(int(config.seed))
  torch.set_num_threads(int(config.torch_threads))
  task_kwargs = OmegaConf.to_container(config.env.task_kwargs)
  run_stages = stages(config)  # [(end frames, task kwargs)]: one stage unless a curriculum
  training_props(config)  # checked before any work
  probe_env = make_grasp_env(config.env.task, seed=int(config.seed), task_kwargs=task_kwargs)
  for _, stage_kwargs in run_stages:  # every stage's task kwargs are checked before any work
    stage_env = (probe_env if stage_kwargs == task_kwargs
                 else make_grasp_env(config.env.task, task_kwargs=stage_kwargs))
    if backend_kwargs(config)["backend"] == "batched" and stage_env.composer_env.substep_hooks_needed:
      raise ValueError("env.backend=batched cannot step worlds that act between physics substeps "
                       "(breakaway): set env.backend=composer")
  actor, critic, normalizer = build_agent(config, probe_env)
  ppo = config.ppo
  loss_kind = ppo.get("loss", "compiled")
  if loss_kind not in LOSS_KINDS:
    raise ValueError(f"unknown ppo.loss {loss_kind!r}; valid: {', '.join(LOSS_KINDS)}")
  compiled = None
  if loss_kind == "compiled":  # ClipPPOLoss's losses, gradients in closed form
    loss_module = LeanClipPPOLoss(actor, critic, clip_epsilon=float(ppo.clip_epsilon),
                                  entropy_coeff=float(ppo.entropy_coeff),
                                  critic_coeff=float(ppo.critic_coeff),
                                  normalize_advantage=bool(ppo.normalize_advantage))
    compiled = CompiledUpdate(loss_module)
  else:
    loss_module = ClipPPOLoss(actor, critic, clip_epsilon=float(ppo.clip_epsilon),
                              entropy_bonus=float(ppo.entropy_coeff) > 0,
                              entropy_coeff=float(ppo.entropy_coeff),
                              critic_coeff=float(ppo.critic_coeff), loss_critic_type="l2",
                              normalize_advantage=bool(ppo.normalize_advantage))
  advantage = GAE(gamma=float(ppo.gamma), lmbda=float(ppo.lmbda), value_network=critic,
                  average_gae=False)
  # fused: one kernel for all parameters instead of a loop over them (the
  # same update rule; per-tensor overhead dominates at this network size).
  optimizer = torch.optim.Adam(loss_module.parameters(), lr=float(ppo.lr), fused=True)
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
      raise ValueError(f"unknown normalization kind {kind!r}; valid: {', '.join(NORMALIZATION_KINDS)}")
    if kind == "physical":
      normalizer.set_physical_scales(*physical_statistics())
    else:
      observations = collect_normalizer_statistics(probe_env, int(config.normalization.init_steps),
                                                   seed=int(config.seed))
      normalizer.set_statistics(observations)
  reward_scale = float(ppo.reward_scale)
  total_frames = int(config.collector.total_frames)
  summary = {"iterations": iteration, "frames": frames, "checkpoint": str(checkpoint_path)}
  if all(end <= frames for end, _ in run_stages):
    return summary
  batch = int(config.collector.frames_per_batch)
  buffer = None
  if loss_kind == "torchrl":  # the compiled update slices the batch itself
    buffer = ReplayBuffer(storage=LazyTensorStorage(batch), sampler=SamplerWithoutReplacement(),
                          batch_size=int(ppo.minibatch_size))
  log = TrainingLog(out, tensorboard=bool(config.logging.tensorboard),
                    resume_iteration=iteration if resume else None)
  updates_per_epoch = max(batch // int(ppo.minibatch_size), 1)

  snapshot_every = int(config.logging.get("snapshot_every") or 0)

  def checkpoint(path=None):
    save_checkpoint(path or checkpoint_path, {
        "actor": actor.state_dict(), "critic": critic.state_dict(),
        "optimizer": optimizer.state_dict(), "torch_rng": torch.get_rng_state(),
        "iteration": iteration, "frames": frames, "config": OmegaConf.to_container(config)})

  bar = tqdm(total=total_frames, initial=frames, unit="frames", disable=not progress,
             dynamic_ncols=True)
  between_iterations = True  # the weights, counters and log agree (safe to checkpoint)
  collector = None
  try:
    for stage_end, stage_kwargs in run_stages:
      if stage_end <= frames:  # done before a resume, or by a collector's last whole batch
        continue
      # A fresh collector per stage (and per resumed run) resets its worlds,
      # seeded past the episodes already drawn; no episode spans two collectors.
      collector = make_collector(config, actor, stage_end - frames,
                             int(config.seed) + 1000 * (iteration + 1), stage_kwargs)
      tracker = EpisodeTracker()
      start = time.perf_counter()
      for data in collector:
        between_iterations = False
        collect_seconds = time.perf_counter() - start
        update_start = time.perf_counter()
        finished = tracker.update(data)
        # The critic learns scaled returns; the logs keep the task's reward.
        data["next", "reward"] = data["next", "reward"] * reward_scale
        with torch.no_grad():
          advantage(data)
        if compiled is not None:
          losses = compiled.run(optimizer, data.reshape(-1), int(ppo.epochs),
                                int(ppo.minibatch_size), float(ppo.max_grad_norm))
        else:
          losses = _torchrl_update(loss_module, optimizer, buffer, data.reshape(-1),
                                   int(ppo.epochs), updates_per_epoch, float(ppo.max_grad_norm))
        collector.update_policy_weights_()
        update_seconds = time.perf_counter() - update_start
        iteration += 1
        frames += data.numel()
        row = _progress_row(iteration, frames, data.numel(), collect_seconds, update_seconds,
                            losses, finished)
        log.write(row)
        bar.update(data.numel())
        bar.set_postfix(ret=row.get("episode_return", float("nan")), fps=row["fps"])
        between_iterations = True
        if iteration % int(config.logging.checkpoint_every) == 0:
          checkpoint()
        if snapshot_every and iteration % snapshot_every == 0:  # kept, for choosing among them
          checkpoint(out / "snapshots" / f"iteration_{iteration:05d}.pt")
        start = time.perf_counter()
      collector.shutdown()
      collector = None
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
  return summary
