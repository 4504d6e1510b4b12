"""Collection in worker processes without TorchRL's per-step machinery.

TorchRL's collectors are general: per control step they check specs, move
tensordicts through ``step_mdp`` and the partial-reset merge and track
trajectory ids, which costs 12–20 % of a worker's control step over eight
batched grasp worlds (``python benchmarks/worker_profile.py``). For those
worlds the loop is short: draw the actions, step every world, reset the
worlds whose episode ended. :class:`LeanCollector` runs that loop in
``len(env_kwargs)`` processes, each over the
:class:`~graspsuite.batched.GraspWorlds` of one :class:`GraspEnv`, writing
each step's row straight into a shared-memory batch.

With ``draw="torch"`` it yields, batch for batch, what
``MultiSyncCollector(..., cat_results="stack")`` yields over the same
environments with the same seeds: the same keys (all but
``("collector", "traj_ids")``, which training does not read), shape
``[workers, worlds, steps]``, the same values bit for bit
(``tests/test_lean_collector.py``): the workers seed torch as
:func:`~agents.training.torchrl_env.make_grasp_env` does and draw their actions with
the same policy in the same order. The default, ``draw="compiled"``, draws
the same noise and computes the same numbers in one compiled call per step
(:mod:`agents.training.compiled_draw`), within float32 round-off of the actor's;
contacts amplify a difference in the last bit, so its trajectories part
from the bit-for-bit ones sooner or later (a run is another draw of its
seed; docs/log.md compares their learning).

The policy's parameters live in shared memory: :meth:`update_policy_weights_`
copies the learner's weights there, and each worker copies them into its own
policy as it starts a batch.
"""

from __future__ import annotations

import copy
import math
import time
import traceback

import numpy as np
import torch
from tensordict import TensorDict

from agents.training.worker_processes import worker_context
from graspsuite.tasks.grasp import POLICY_OBSERVATION_SIZE
from graspsuite.tasks.grasp_world import ACTION_MINIMUM
from graspsuite.tasks.rewards import TERM_NAMES

_COLLECT, _CLOSE = "collect", "close"
_DRAWN = ("loc", "scale", "action", "action_log_prob")  # SamplingPolicy.sample's order


def _copy_weights(target, source):
  """``target``'s parameters and buffers set to ``source``'s, in place."""
  with torch.no_grad():
    for into, value in zip(target.state_dict().values(), source.state_dict().values()):
      into.copy_(value)


class CollectorError(RuntimeError):
  """A worker failed or died; the batch it was collecting is lost."""


def empty_batch(num_worlds, steps, observation_size, action_size):
  """A zeroed batch of one worker: ``[num_worlds, steps]`` rows of every key."""
  def zeros(*shape, dtype=torch.float32):
    return torch.zeros((num_worlds, steps) + shape, dtype=dtype)
  def step_keys():
    return {"observation": zeros(observation_size), "reward_terms": zeros(len(TERM_NAMES)),
            "stable_grasp": zeros(1), "physics_error": zeros(1),
            "done": zeros(1, dtype=torch.bool), "terminated": zeros(1, dtype=torch.bool),
            "truncated": zeros(1, dtype=torch.bool)}
  batch = step_keys()
  batch.update(action=zeros(action_size), loc=zeros(action_size), scale=zeros(action_size),
               action_log_prob=zeros())
  batch["next"] = dict(step_keys(), reward=zeros(1))
  return TensorDict(batch, batch_size=[num_worlds, steps])


def torch_draw(policy):
  """``policy.sample`` (a :class:`~agents.training.sampling_policy.SamplingPolicy`) over
  NumPy: observation (N, inputs) float64 to (loc, scale, action, log_prob)
  float32 arrays; the observation rounded to float32 first."""
  def draw(observation):
    with torch.no_grad():
      return tuple(value.numpy() for value in
                   policy.sample(torch.as_tensor(observation, dtype=torch.float32)))
  return draw


DRAWS = ("compiled", "torch")


def make_draw(policy, kind):
  """The worker's draw of ``kind`` (:data:`DRAWS`) for ``policy``: the
  compiled one (:mod:`agents.training.compiled_draw`, the default) or the actor's own
  operations (bit for bit ``MultiSyncCollector``'s)."""
  if kind not in DRAWS:
    raise ValueError(f"unknown draw {kind!r}; valid: {', '.join(DRAWS)}")
  if kind == "torch":
    return torch_draw(policy)
  from agents.training.compiled_draw import CompiledDraw  # pylint: disable=import-outside-toplevel
  return CompiledDraw(policy)


_DIED = "a collector worker died (killed, or out of memory)"


class _WorkerLoop:
  """One worker's worlds and draw, and the rows it writes (see the module docstring)."""

  def __init__(self, env_kwargs, draw, batch):
    from agents.training.torchrl_env import make_grasp_env  # pylint: disable=import-outside-toplevel
    env = make_grasp_env(**env_kwargs)  # seeds this process's torch generator (torch_seed)
    self._worlds = env.worlds
    self._draw = draw
    # NumPy views of the batch's tensors by key (a shared tensordict is locked;
    # its tensors are not), written row by row.
    self._columns = {key: batch.get(key).numpy() for key in batch.keys(True, True)}
    self._steps = batch.batch_size[1]
    n = self._worlds.num_worlds
    self._observation = self._worlds.reset()
    # What the root of the next row holds besides the observation: the read-outs
    # after a reset (zeros) or after the last step.
    self._terms = np.zeros((n, len(TERM_NAMES)))
    self._stable = np.zeros(n)

  def collect(self, part_seconds=None):
    """Fills the batch. ``part_seconds``: a dict to which the seconds of the
    batch (``"batch"``), of the action draws (``"draw"``), of the resets
    (``"reset"``) and of each part of the worlds' steps (the batched
    backend's ``STEP_PARTS``) are added."""
    worlds, draw, columns = self._worlds, self._draw, self._columns
    n = worlds.num_worlds
    timed = part_seconds is not None
    clock = time.perf_counter
    batch_start = clock()
    for t in range(self._steps):
      lap = clock() if timed else 0.0
      drawn = dict(zip(_DRAWN, draw(self._observation)))
      actions = drawn["action"].astype(np.float64).reshape(n, -1)
      if timed:
        part_seconds["draw"] = part_seconds.get("draw", 0.0) + clock() - lap
        step = worlds.step(actions, part_seconds=part_seconds)
      else:
        step = worlds.step(actions)
      done, terminated = step.last.reshape(n, 1), step.terminated.reshape(n, 1)
      row = {
          "observation": self._observation, "reward_terms": self._terms,
          "stable_grasp": self._stable.reshape(n, 1),
          ("next", "observation"): step.observation, ("next", "reward"): step.reward.reshape(n, 1),
          ("next", "reward_terms"): step.reward_terms,
          ("next", "stable_grasp"): step.stable_grasp.reshape(n, 1),
          ("next", "physics_error"): step.physics_error.reshape(n, 1),
          ("next", "done"): done, ("next", "terminated"): terminated,
          ("next", "truncated"): done & ~terminated}
      row.update(drawn)
      for key, value in row.items():  # NumPy casts as torch.as_tensor(value, float32) does
        columns[key][:, t] = value
      # The root of the next row: the read-outs after this step, or after a
      # reset. (Its done flags and physics error stay zero: a world whose
      # episode ended at this step is reset before its next row.)
      self._terms = step.reward_terms
      self._stable = step.stable_grasp.astype(float)
      if step.last.any():
        lap = clock() if timed else 0.0
        self._observation = worlds.reset(step.last)
        if timed:
          part_seconds["reset"] = part_seconds.get("reset", 0.0) + clock() - lap
        self._terms = np.where(step.last[:, None], 0.0, self._terms)
        self._stable = np.where(step.last, 0.0, self._stable)
      else:
        self._observation = step.observation
    if timed:
      part_seconds["batch"] = part_seconds.get("batch", 0.0) + clock() - batch_start


def _worker(env_kwargs, shared_policy, batch, connection, torch_threads, draw, time_parts=False):
  from agents.cli import ignore_stop_signals  # pylint: disable=import-outside-toplevel
  ignore_stop_signals()
  torch.set_num_threads(torch_threads)
  try:
    policy = copy.deepcopy(shared_policy)  # this process's own copy, refreshed per batch
    loop = _WorkerLoop(env_kwargs, make_draw(policy, draw), batch)
    connection.send(("ready", None))
    while connection.recv() == _COLLECT:
      _copy_weights(policy, shared_policy)
      connection.send(("started", None))  # the learner may write the shared weights again
      parts = {} if time_parts else None
      loop.collect(parts)
      connection.send(("batch", parts))
  except (EOFError, BrokenPipeError):
    pass  # the learner is gone: nothing to report to
  except Exception:  # pylint: disable=broad-except  (reported to the learner, which raises)
    connection.send(("error", traceback.format_exc()))
  finally:
    connection.close()


class LeanCollector:
  """Batches of ``frames_per_batch`` frames from one worker process per entry of
  ``env_kwargs`` (keyword arguments of :func:`~agents.training.torchrl_env.make_grasp_env`,
  ``torch_seed`` included), until ``total_frames`` (rounded up to whole batches).

  Args:
    env_kwargs: one dict per worker; every worker must have as many worlds.
    policy: the collection policy (a ``SamplingPolicy``); the workers act with a
      shared-memory copy, refreshed by :meth:`update_policy_weights_`.
    frames_per_batch: frames of every batch, a multiple of workers x worlds.
    total_frames: frames to collect over all batches.
    torch_threads: torch threads of each worker.
    draw: how the workers draw their actions (:data:`DRAWS`): "compiled" (one
      numba call per step, float32 round-off from the actor's numbers) or
      "torch" (the actor's own operations, bit for bit).
    time_parts: each worker times its batch by part (the batched backend
      only: :meth:`_WorkerLoop.collect`); :attr:`part_seconds` then holds the
      last batch's, one dict a worker. The same batches either way.
  """

  def __init__(self, env_kwargs, policy, frames_per_batch, total_frames, torch_threads=1,
               draw="compiled", time_parts=False):
    make_draw(policy, draw)  # refuses an unknown kind or an unsupported network here
    env_kwargs = [dict(kwargs) for kwargs in env_kwargs]
    if not env_kwargs:
      raise ValueError("LeanCollector needs at least one worker")
    worlds = {int(kwargs.get("num_envs", 1)) for kwargs in env_kwargs}
    if len(worlds) != 1:
      raise ValueError(f"every worker must step as many worlds, got {sorted(worlds)}")
    num_worlds = worlds.pop()
    rows = len(env_kwargs) * num_worlds
    if frames_per_batch < rows or frames_per_batch % rows:
      raise ValueError(f"frames_per_batch ({frames_per_batch}) must be a multiple of workers x "
                       f"worlds ({len(env_kwargs)} x {num_worlds} = {rows})")
    steps = frames_per_batch // rows
    self._batches_left = math.ceil(int(total_frames) / int(frames_per_batch))
    self.part_seconds = None  # the last batch's, per worker (time_parts)
    self._source = policy
    self._shared = copy.deepcopy(policy).share_memory()
    self._shared.requires_grad_(False)
    context = worker_context()
    self._processes, self._connections, self._batches = [], [], []
    try:
      for kwargs in env_kwargs:
        batch = empty_batch(num_worlds, steps, POLICY_OBSERVATION_SIZE,
                            len(ACTION_MINIMUM)).share_memory_()
        parent, child = context.Pipe()
        process = context.Process(target=_worker, args=(kwargs, self._shared, batch, child,
                                                        int(torch_threads), draw,
                                                        bool(time_parts)), daemon=True)
        process.start()
        child.close()
        self._processes.append(process)
        self._connections.append(parent)
        self._batches.append(batch)
      for connection in self._connections:
        self._receive(connection, "ready")
    except BaseException:
      self.shutdown()
      raise

  def _receive(self, connection, expected):
    try:
      kind, detail = connection.recv()
    except (EOFError, ConnectionError):  # a closed pipe, or reset while the worker wrote
      raise CollectorError(_DIED) from None
    if kind == "error":
      raise CollectorError(f"a collector worker failed:\n{detail}")
    if kind != expected:
      raise CollectorError(f"a collector worker sent {kind!r}, expected {expected!r}")
    return detail

  def _start_batch(self):
    """Every worker starts a batch; returns once each has copied the weights."""
    for connection in self._connections:
      try:
        connection.send(_COLLECT)
      except ConnectionError:
        raise CollectorError(_DIED) from None
    for connection in self._connections:
      self._receive(connection, "started")

  def __iter__(self):
    while self._batches_left > 0:
      self._start_batch()
      parts = [self._receive(connection, "batch") for connection in self._connections]
      self.part_seconds = parts if parts[0] is not None else None
      self._batches_left -= 1
      yield torch.stack(self._batches)  # a copy: the next batch refills the shared ones

  def update_policy_weights_(self):
    """The workers act with the policy's current weights from the next batch
    they start on."""
    _copy_weights(self._shared, self._source)

  def shutdown(self, timeout=5.0):
    """Ends the workers: each is asked to close (one collecting a batch ends it
    first); those still running after ``timeout`` seconds in all are
    terminated, and killed if that does not end them within 2 s."""
    for connection in self._connections:
      try:
        connection.send(_CLOSE)
      except (BrokenPipeError, OSError):
        pass
    deadline = time.monotonic() + timeout
    for process in self._processes:
      process.join(timeout=max(0.0, deadline - time.monotonic()))
    for process in self._processes:
      if process.is_alive():
        process.terminate()
    for process in self._processes:
      process.join(timeout=2.0)
      if process.is_alive():
        process.kill()
        process.join()
    for connection in self._connections:
      connection.close()
    self._processes, self._connections = [], []
