"""A TorchRL environment around graspsuite composer tasks.

TorchRL's ``DMControlWrapper`` refuses composer environments and seeds them by
writing ``task._random``, which composer tasks lack; this small ``EnvBase``
does both properly. It returns the paper's state as one float32
``observation`` vector (the task's policy observables, concatenated in the
task's order), the six unweighted reward terms as ``reward_terms`` (for
logging), ``stable_grasp`` (1 while the hand holds the object stably) and
``physics_error`` (1 on the step where unstable physics ended the episode).
Failures end an episode as ``terminated``; the time limit as ``truncated``.

With ``num_envs > 1`` one process steps that many independent environments
and returns stacked tensors (batch size ``[num_envs]``), so TorchRL's
per-step overhead (policy call, tensordict handling) is paid once per batch.
Environment ``i`` is seeded with ``seed + i``: the transitions are those of
``num_envs`` separate single environments with those seeds, whichever
``backend`` steps them (:data:`BACKENDS`; ``"batched"`` advances the physics
of all of them in one call on all cores, :mod:`graspsuite.batched`).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from graspsuite.batched import BatchedGraspEnvironment, SequentialWorlds
from graspsuite.tasks.rewards import TERM_NAMES

# How the worlds are stepped: "composer" (each environment's own step, in
# turn) or "batched" (graspsuite.batched: every world's physics in one call on
# all cores, the same transitions bit for bit).
BACKENDS = ("composer", "batched")


def make_grasp_env(task="train", seed=0, task_kwargs=None, num_envs=1, device="cpu",
                   torch_seed=None, backend="composer", physics_threads=None, props=None):
  """Module-level factory (picklable for collector workers).

  ``torch_seed`` also seeds the calling process's torch generator: a collector
  worker builds its environment with this factory, so its policy's sampling
  noise becomes reproducible too.
  """
  if torch_seed is not None:
    torch.manual_seed(int(torch_seed))
  return GraspEnv(task=task, seed=seed, task_kwargs=task_kwargs, num_envs=num_envs, device=device,
                  backend=backend, physics_threads=physics_threads, props=props)


class GraspEnv(EnvBase):
  """TorchRL view of ``num_envs`` copies of ``graspsuite.suite.load("grasp", task)``
  (``props``: one prop name per copy, see :class:`~graspsuite.batched.worlds.ComposerWorlds`)."""

  def __init__(self, task="train", seed=0, task_kwargs=None, num_envs=1, device="cpu",
               backend="composer", physics_threads=None, props=None):
    if num_envs < 1:
      raise ValueError(f"num_envs must be at least 1, got {num_envs}")
    if backend not in BACKENDS:
      raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    self._backend = backend
    self._physics_threads = physics_threads
    self._num_envs = int(num_envs)
    batch = torch.Size([num_envs]) if num_envs > 1 else torch.Size([])
    super().__init__(device=device, batch_size=batch)
    self._task_name = task
    self._task_kwargs = dict(task_kwargs or {})
    self._props = None if props is None else tuple(props)
    self._build(seed)
    spec = self.composer_env.action_spec()
    self.observation_spec = Composite(
        observation=Unbounded(shape=batch + (self._observation_size,), dtype=torch.float32,
                              device=device),
        reward_terms=Unbounded(shape=batch + (len(TERM_NAMES),), dtype=torch.float32, device=device),
        stable_grasp=Unbounded(shape=batch + (1,), dtype=torch.float32, device=device),
        physics_error=Unbounded(shape=batch + (1,), dtype=torch.float32, device=device),
        shape=batch)
    low = torch.tensor(spec.minimum, dtype=torch.float32).expand(batch + spec.shape)
    high = torch.tensor(spec.maximum, dtype=torch.float32).expand(batch + spec.shape)
    self.action_spec = Bounded(low=low.clone(), high=high.clone(), shape=batch + spec.shape,
                               dtype=torch.float32, device=device)
    self.reward_spec = Unbounded(shape=batch + (1,), dtype=torch.float32, device=device)
    flag = Categorical(n=2, shape=batch + (1,), dtype=torch.bool, device=device)
    self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                               shape=batch)

  def _build(self, seed):
    self._seed = int(seed)
    if self._backend == "batched":
      self._worlds = BatchedGraspEnvironment(self._task_name, self._num_envs, self._seed,
                                             self._task_kwargs,
                                             physics_threads=self._physics_threads,
                                             props=self._props)
    else:
      self._worlds = SequentialWorlds(self._task_name, self._num_envs, self._seed,
                                      self._task_kwargs, props=self._props)
    self._observation_size = self._worlds.observation_size

  @property
  def backend(self):
    return self._backend

  @property
  def worlds(self):
    """The :class:`~graspsuite.batched.GraspWorlds` behind this environment."""
    return self._worlds

  @property
  def composer_env(self):
    """The (first) composer environment."""
    return self._worlds.environments[0]

  @property
  def task(self):
    return self._worlds.tasks[0]

  def _pack(self, observation, terms, stable, physics_error, reward, done, terminated):
    """Wraps per-world arrays in a tensordict of the env's batch size."""
    n = self._num_envs
    data = {
        "observation": torch.as_tensor(observation, dtype=torch.float32),
        "reward_terms": torch.as_tensor(terms, dtype=torch.float32),
        "stable_grasp": torch.as_tensor(stable, dtype=torch.float32).reshape(n, 1),
        "physics_error": torch.as_tensor(physics_error, dtype=torch.float32).reshape(n, 1),
        "done": torch.as_tensor(done).reshape(n, 1),
        "terminated": torch.as_tensor(terminated).reshape(n, 1),
        "reward": torch.as_tensor(reward, dtype=torch.float32).reshape(n, 1),
    }
    data["truncated"] = data["done"] & ~data["terminated"]
    if n == 1:
      data = {k: v[0] for k, v in data.items()}
    return TensorDict(data, batch_size=self.batch_size)

  def _reset(self, tensordict=None, **kwargs):
    n = self._num_envs
    mask = None
    if tensordict is not None and "_reset" in tensordict.keys():
      mask = tensordict["_reset"].reshape(-1).numpy().astype(bool)
    observation = self._worlds.reset(mask)
    terms = np.zeros((n, len(TERM_NAMES)))
    stable = np.zeros(n)
    if mask is not None:  # worlds not reset keep their current read-outs
      for i in np.flatnonzero(~mask):
        task = self._worlds.tasks[i]
        terms[i] = task.reward_term_array
        stable[i] = float(task.stable_grasp_now)
    flags = np.zeros(n, dtype=bool)
    return self._pack(observation, terms, stable, np.zeros(n), np.zeros(n), flags,
                      flags.copy()).exclude("reward")

  def _step(self, tensordict):
    actions = tensordict["action"].detach().cpu().numpy().astype(np.float64).reshape(
        self._num_envs, -1)
    out = self._worlds.step(actions)
    return self._pack(out.observation, out.reward_terms, out.stable_grasp, out.physics_error,
                      out.reward, out.last, out.terminated)

  def _set_seed(self, seed):
    # A composer environment draws everything from the random state it was
    # built with: rebuild the environments with the new seeds.
    self._build(0 if seed is None else seed)
    return seed
