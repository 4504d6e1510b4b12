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
in turn and returns stacked tensors (batch size ``[num_envs]``), so TorchRL's
per-step overhead (policy call, tensordict handling) is paid once per batch.
Environment ``i`` is seeded with ``seed + i``: the transitions are those of
``num_envs`` separate single environments with those seeds.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from graspsuite import suite
from graspsuite.tasks.rewards import TERM_NAMES


def make_grasp_env(task="train", seed=0, task_kwargs=None, num_envs=1, device="cpu",
                   torch_seed=None):
  """Module-level factory (picklable for collector workers).

  ``torch_seed`` also seeds the calling process's torch generator: a collector
  worker builds its environment with this factory, so its policy's sampling
  noise becomes reproducible too.
  """
  if torch_seed is not None:
    torch.manual_seed(int(torch_seed))
  return GraspEnv(task=task, seed=seed, task_kwargs=task_kwargs, num_envs=num_envs, device=device)


class GraspEnv(EnvBase):
  """TorchRL view of ``num_envs`` copies of ``graspsuite.suite.load("grasp", task)``."""

  def __init__(self, task="train", seed=0, task_kwargs=None, num_envs=1, device="cpu"):
    if num_envs < 1:
      raise ValueError(f"num_envs must be at least 1, got {num_envs}")
    self._num_envs = int(num_envs)
    batch = torch.Size([num_envs]) if num_envs > 1 else torch.Size([])
    super().__init__(device=device, batch_size=batch)
    self._task_name = task
    self._task_kwargs = dict(task_kwargs or {})
    self._build(seed)
    spec = self._envs[0].action_spec()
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
    self._envs = [suite.load("grasp", self._task_name, seed=self._seed + i,
                             task_kwargs=self._task_kwargs) for i in range(self._num_envs)]
    self._keys = self._envs[0].task.policy_observation_keys
    shapes = self._envs[0].observation_spec()
    sizes = [int(np.prod(shapes[key].shape)) for key in self._keys]
    ends = np.cumsum(sizes).tolist()
    self._slices = list(zip([0] + ends[:-1], ends))
    self._observation_size = ends[-1]
    # The latest observation of each environment (kept for partial resets).
    self._last_obs = np.zeros((self._num_envs, self._observation_size), dtype=np.float32)

  @property
  def composer_env(self):
    """The (first) composer environment."""
    return self._envs[0]

  @property
  def task(self):
    return self._envs[0].task

  def _write_observation(self, timestep, row):
    """The policy observables of ``timestep``, concatenated into ``row``."""
    observation = timestep.observation
    for key, (start, stop) in zip(self._keys, self._slices):
      row[start:stop] = np.ravel(observation[key])

  def _new_arrays(self):
    """Fresh per-step arrays (the returned tensors share their memory)."""
    n = self._num_envs
    return (np.empty((n, self._observation_size), dtype=np.float32),
            np.empty((n, len(TERM_NAMES)), dtype=np.float32),
            np.zeros((n, 1), dtype=np.float32), np.zeros((n, 1), dtype=np.float32),
            np.zeros((n, 1), dtype=np.float32),
            np.zeros((n, 1), dtype=bool), np.zeros((n, 1), dtype=bool))

  def _pack(self, observation, terms, stable, physics_error, reward, done, terminated):
    """Wraps the per-step arrays in a tensordict of the env's batch size."""
    data = {
        "observation": torch.from_numpy(observation),
        "reward_terms": torch.from_numpy(terms),
        "stable_grasp": torch.from_numpy(stable),
        "physics_error": torch.from_numpy(physics_error),
        "done": torch.from_numpy(done),
        "terminated": torch.from_numpy(terminated),
        "truncated": torch.from_numpy(done & ~terminated),
        "reward": torch.from_numpy(reward),
    }
    if self._num_envs == 1:
      data = {k: v[0] for k, v in data.items()}
    return TensorDict(data, batch_size=self.batch_size)

  def _reset(self, tensordict=None, **kwargs):
    mask = None
    if tensordict is not None and "_reset" in tensordict.keys():
      mask = tensordict["_reset"].reshape(-1).tolist()
    observation, terms, stable, physics_error, reward, done, terminated = self._new_arrays()
    for i, env in enumerate(self._envs):
      if mask is None or mask[i]:
        self._write_observation(env.reset(), self._last_obs[i])
        terms[i] = 0.0
      else:  # Not reset: keep its current observation.
        terms[i] = env.task.reward_term_array
        stable[i] = float(env.task.stable_grasp_now)
      observation[i] = self._last_obs[i]
    return self._pack(observation, terms, stable, physics_error, reward, done,
                      terminated).exclude("reward")

  def _step(self, tensordict):
    actions = tensordict["action"].detach().cpu().numpy().astype(np.float64).reshape(
        self._num_envs, -1)
    observation, terms, stable, physics_error, reward, done, terminated = self._new_arrays()
    for i, (env, action) in enumerate(zip(self._envs, actions)):
      timestep = env.step(action)
      self._write_observation(timestep, observation[i])
      task = env.task
      terms[i] = task.reward_term_array
      stable[i] = float(task.stable_grasp_now)
      reward[i] = timestep.reward
      if timestep.last():
        done[i] = True
        terminated[i] = timestep.discount == 0.0
        physics_error[i] = float(task.physics_failed)
    self._last_obs[:] = observation
    return self._pack(observation, terms, stable, physics_error, reward, done, terminated)

  def _set_seed(self, seed):
    # A composer environment draws everything from the random state it was
    # built with: rebuild the environments with the new seeds.
    self._build(0 if seed is None else seed)
    return seed
