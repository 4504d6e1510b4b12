"""Physics of many worlds at once, without the GIL.

MuJoCo's Python bindings release the GIL inside ``mj_step``, but a Python
loop over worlds takes it back between calls, and the small calls around a
step serialise on it. Here the loop itself is compiled (numba) and calls
``libmujoco``'s C functions directly on each world's ``mjModel`` and
``mjData`` (their addresses), so a whole control step of every world runs in
one call that holds no Python lock, spread over numba's threads.

Each world is advanced exactly as ``dm_control``'s ``Physics.step(n)`` does
with ``legacy_step`` (composer's default): ``mj_step2``, ``n - 1`` full
``mj_step`` calls and a closing ``mj_step1`` (plain ``mj_step`` calls and a
closing ``mj_step1`` for RK4), so the trajectories are bit for bit the
composer environment's. A world whose MuJoCo warning counters grew during the
step (a bad acceleration, a non-finite state) is reported as diverged, the
test ``Physics.check_invalid_state`` makes.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np
from numba import typed

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.mujoco_functions import mj_step, mj_step1, mj_step2


@numba.njit(nogil=True, cache=True)
def _advance_one(model, data, warnings, substeps, rk4):
  before = warnings.copy()
  if rk4:
    for _ in range(substeps):
      mj_step(model, data)
  else:
    mj_step2(model, data)
    for _ in range(substeps - 1):
      mj_step(model, data)
  mj_step1(model, data)
  for k in range(warnings.shape[0]):
    if warnings[k] > before[k]:
      return True
  return False


@numba.njit(nogil=True, parallel=True, cache=True)
def _advance_parallel(models, datas, warnings, substeps, rk4, worlds, diverged):
  for k in numba.prange(worlds.shape[0]):
    i = worlds[k]
    diverged[i] = _advance_one(models[i], datas[i], warnings[i], substeps, rk4)


@numba.njit(nogil=True, cache=True)
def _advance_serial(models, datas, warnings, substeps, rk4, worlds, diverged):
  for k in range(worlds.shape[0]):
    i = worlds[k]
    diverged[i] = _advance_one(models[i], datas[i], warnings[i], substeps, rk4)


def _use_numbas_thread_pool():
  """numba's own thread pool (its workqueue layer) rather than OpenMP, unless
  ``NUMBA_THREADING_LAYER`` says otherwise; chosen at the first parallel call.

  An OpenMP launch sets the calling thread's OpenMP thread count, which torch
  shares (a process that set torch to one thread found two after a physics
  call), and OpenMP's spinning threads lose 2.3-2.7x when the cores are busy
  (16 worlds on 2 loaded cores; docs/log.md)."""
  if numba.config.THREADING_LAYER == "default":  # NUMBA_THREADING_LAYER unset
    numba.config.THREADING_LAYER = "workqueue"


class MultiWorldStepper:
  """Advances a fixed set of (MjModel, MjData) pairs by ``substeps`` physics steps.

  Args:
    models: one ``mujoco.MjModel`` per world (the same object may repeat).
    datas: one ``mujoco.MjData`` per world.
    substeps: physics steps per control step.
    threads: numba threads for :meth:`advance` (default: numba's, one per core).
  """

  def __init__(self, models, datas, substeps, threads=None):
    if len(models) != len(datas) or not datas:
      raise ValueError(f"need one model per data and at least one world, got {len(models)} "
                       f"models and {len(datas)} datas")
    if int(substeps) < 1:
      raise ValueError(f"substeps must be at least 1, got {substeps}")
    self._keep = (list(models), list(datas))  # the addresses below stay valid while these live
    self._models = np.array([m._address for m in models], dtype=np.int64)  # pylint: disable=protected-access
    self._datas = np.array([d._address for d in datas], dtype=np.int64)  # pylint: disable=protected-access
    self._warnings = typed.List([d.warning.number for d in datas])  # views into each mjData
    self._substeps = int(substeps)
    self._rk4 = all(m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 for m in models)
    if not self._rk4 and any(m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 for m in models):
      raise ValueError("all worlds must use the same kind of integrator (RK4 or not)")
    self._threads = None if threads is None else max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS))
    self._all = np.arange(len(datas), dtype=np.int64)
    self._diverged = np.zeros(len(datas), dtype=np.bool_)

  @property
  def num_worlds(self):
    return len(self._datas)

  @property
  def threads(self):
    """The threads :meth:`advance` steps the worlds on."""
    return numba.config.NUMBA_NUM_THREADS if self._threads is None else self._threads

  def advance(self, worlds=None):
    """Steps ``worlds`` (indices; default all) on numba's threads; returns the
    diverged flags of every world (valid for the stepped ones).

    With one thread the worlds are stepped in the calling thread
    (:meth:`advance_serial`): handing one thread's work to numba's pool costs
    10-20 us a world-step, 10-15 % of calm physics, in a process whose
    other core is busy or idle alike (docs/log.md)."""
    if self.threads == 1:
      return self.advance_serial(worlds)
    _use_numbas_thread_pool()
    worlds = self._all if worlds is None else np.asarray(worlds, dtype=np.int64)
    if self._threads is not None:
      numba.set_num_threads(self._threads)
    _advance_parallel(self._models, self._datas, self._warnings, self._substeps, self._rk4, worlds,
             self._diverged)
    return self._diverged

  def advance_serial(self, worlds=None):
    """Steps ``worlds`` one after the other in the calling thread, without the GIL
    (for a caller that runs its own threads)."""
    worlds = self._all if worlds is None else np.asarray(worlds, dtype=np.int64)
    _advance_serial(self._models, self._datas, self._warnings, self._substeps, self._rk4, worlds,
           self._diverged)
    return self._diverged
