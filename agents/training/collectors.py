"""The collector a config asks for: the lean collector (the default), TorchRL's
MultiSyncCollector (its reference), its single-process Collector (debugging
in one process, the tests' tiny runs) or its RayCollector (a cluster).

Every collector's worlds are seeded ``seed + i`` for the i-th world overall,
and each worker seeds its torch generator (its policy's sampling noise) with
``seed + worker``; the lean collector yields MultiSyncCollector's batches bit
for bit with ``collector.draw=torch`` (tests/test_lean_collector.py).
"""

from __future__ import annotations

import datetime

from omegaconf import OmegaConf
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.weight_update import SharedMemWeightSyncScheme

from agents.training.lean_collector import DRAWS, LeanCollector
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import BACKENDS, make_grasp_env
from graspsuite.entities.props import PROP_NAMES

COLLECTOR_KINDS = ("single", "multisync", "lean", "ray")


def make_collector(config, actor, frames_left, seed):
  """The collector of ``config`` (a stage's whole config) for ``frames_left``
  frames of ``actor``'s stochastic policy, its worlds seeded from ``seed``."""
  kind, workers = config.collector.kind, int(config.collector.workers)
  task_kwargs = OmegaConf.to_container(config.env.task_kwargs)
  env_kwargs = {"task": config.env.task, "task_kwargs": task_kwargs,
                "num_envs": int(config.collector.envs_per_worker), **backend_kwargs(config)}
  stride = int(config.collector.envs_per_worker)  # seeds: seed + i for every environment
  props = training_props(config)
  if kind not in COLLECTOR_KINDS:
    raise ValueError(f"unknown collector kind {kind!r}; valid: {', '.join(COLLECTOR_KINDS)}")
  common = dict(frames_per_batch=int(config.collector.frames_per_batch), total_frames=frames_left,
                auto_register_policy_transforms=False)
  draw = str(config.collector.get("draw", "compiled"))
  if draw not in DRAWS:
    raise ValueError(f"unknown collector.draw {draw!r}; valid: {', '.join(DRAWS)}")
  # The actor's own draw, without a distribution object per call (bit for bit the same).
  policy = SamplingPolicy(actor)
  if kind == "single":
    return Collector(make_grasp_env, policy, create_env_kwargs=dict(
        env_kwargs, seed=seed, props=worker_props(props, 0, stride)), **common)
  # Each worker seeds its torch generator (its policy's sampling noise) too.
  worker_kwargs = [dict(env_kwargs, seed=seed + stride * i, torch_seed=seed + i,
                        props=worker_props(props, i, stride)) for i in range(workers)]
  if kind == "ray":
    return _ray_collector(config, policy, worker_kwargs, common)
  # Each worker's batch timed by part (logging.part_seconds: part_seconds.csv).
  time_parts = bool(OmegaConf.select(config, "logging.part_seconds", default=False))
  if time_parts and (kind != "lean" or env_kwargs["backend"] != "batched"):
    raise ValueError("logging.part_seconds needs collector.kind=lean and env.backend=batched")
  if kind == "lean":  # MultiSyncCollector's batches (bit for bit with draw=torch), leaner
    return LeanCollector(worker_kwargs, policy, common["frames_per_batch"], frames_left,
                         torch_threads=int(config.torch_threads), draw=draw, time_parts=time_parts)
  return MultiSyncCollector(
      [make_grasp_env] * workers, policy, num_workers=workers,
      create_env_kwargs=worker_kwargs,
      cat_results="stack",
      # Workers act with the weights of the last update_policy_weights_() only.
      weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)}, **common)


def backend_kwargs(config):
  """``backend`` and ``physics_threads`` of the config's environment. The
  physics threads default to one per core in a single process and one per
  worker process otherwise (the workers already fill the cores)."""
  backend = config.env.get("backend", "composer")
  if backend not in BACKENDS:
    raise ValueError(f"unknown env.backend {backend!r}; valid: {', '.join(BACKENDS)}")
  threads = config.env.get("physics_threads")
  if threads is None and config.collector.kind != "single":
    threads = 1
  return {"backend": backend, "physics_threads": None if threads is None else int(threads)}


def training_props(config):
  """``env.props`` as a list of prop names (None: every world has
  ``env.task_kwargs.prop``); a ValueError names an unknown prop."""
  props = config.env.get("props")
  if props is None:
    return None
  if OmegaConf.is_config(props):
    props = OmegaConf.to_container(props)
  props = [str(prop) for prop in ([props] if isinstance(props, str) else props)]
  unknown = sorted(set(props) - set(PROP_NAMES))
  if not props or unknown:
    raise ValueError(f"env.props must list props of {', '.join(PROP_NAMES)}, got {props}")
  return props


def worker_props(props, worker, worlds_per_worker):
  """The props of one worker's worlds: ``props`` cycled over all workers'
  worlds in order (world ``j`` overall gets ``props[j % len(props)]``), or
  None when ``props`` is None."""
  if props is None:
    return None
  first = worker * worlds_per_worker
  return [props[(first + i) % len(props)] for i in range(worlds_per_worker)]


# TorchRL's Ray weight sync joins the learner and every remote collector in one
# torch.distributed group and waits 60 s (its module's _DIST_TIMEOUT) for all of
# them; remote collectors that import torch and build their worlds on a loaded
# machine can take longer. Ten minutes, on the learner and (through Ray's
# worker setup hook) on every Ray worker.
RAY_WEIGHT_SYNC_TIMEOUT = datetime.timedelta(minutes=10)


def patient_ray_weight_sync():
  """Gives TorchRL's Ray weight-sync rendezvous :data:`RAY_WEIGHT_SYNC_TIMEOUT`."""
  from torchrl.weight_update import _ray  # pylint: disable=import-outside-toplevel
  _ray._DIST_TIMEOUT = RAY_WEIGHT_SYNC_TIMEOUT  # pylint: disable=protected-access


def ray_init_config(config, workers):
  """``ray.init``'s keyword arguments for ``workers`` remote collectors: the
  cluster at ``collector.ray_address``, or a local instance of ``workers``
  CPUs; every Ray worker runs :func:`patient_ray_weight_sync` as it starts.
  (Ray already initialised by the caller is used as it is.)"""
  address = config.collector.get("ray_address") or None
  init = {"address": address, "ignore_reinit_error": True,
          "runtime_env": {"worker_process_setup_hook":
                          "agents.training.collectors.patient_ray_weight_sync"}}
  if address is None:
    init.update(num_cpus=workers, include_dashboard=False)
  return init


def _ray_collector(config, policy, worker_kwargs, common):
  """TorchRL's RayCollector: ``workers`` remote collectors on a Ray cluster
  (``collector.ray_address``; empty: a local Ray instance), synchronous, so
  every batch comes from the latest weights, as with ``multisync``."""
  try:
    from torchrl.collectors.distributed import RayCollector  # pylint: disable=import-outside-toplevel
    import ray  # noqa: F401  pylint: disable=import-outside-toplevel,unused-import
  except ImportError as error:
    raise ValueError("collector.kind=ray needs Ray: pip install 'graspsuite[ray]'") from error
  workers = len(worker_kwargs)
  patient_ray_weight_sync()
  common = dict(common)
  common.pop("auto_register_policy_transforms", None)
  return RayCollector(
      [make_grasp_env] * workers, policy, num_collectors=workers, sync=True,
      collector_class=Collector,
      collector_kwargs=[{"create_env_kwargs": kwargs} for kwargs in worker_kwargs],
      ray_init_config=ray_init_config(config, workers),
      remote_configs={"num_cpus": 1, "memory": 2**30}, **common)
