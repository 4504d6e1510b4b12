"""MuJoCo's C functions for compiled callers.

numba cannot call the Python bindings, but it can call C functions loaded
with ``ctypes``: :func:`library` is the shared library the bindings load,
with the signatures of the functions the compiled kernels call (every
pointer as ``void*``: kernels pass the ``_address`` of an ``MjModel`` or
``MjData`` and ``array.ctypes.data`` of a NumPy array). Kernels that call
them cannot go into numba's on-disk cache; they compile on first use in
each process.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os

import mujoco

# name: extra arguments after (const mjModel*, mjData*)
_SIGNATURES = {
    "mj_step": (), "mj_step1": (), "mj_step2": (), "mj_kinematics": (), "mj_comPos": (),
    "mj_jacSite": (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int),  # jacp, jacr, site id
}


@functools.lru_cache(maxsize=None)
def library():
  """The MuJoCo shared library of the Python bindings, its used functions typed."""
  folder = os.path.dirname(mujoco.__file__)
  candidates = sorted(glob.glob(os.path.join(folder, "libmujoco.so*"))
                      + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
                      + glob.glob(os.path.join(folder, "mujoco*.dll")))
  if not candidates:
    raise ImportError(f"no MuJoCo shared library next to {mujoco.__file__}")
  loaded = ctypes.CDLL(candidates[0])
  for name, extra in _SIGNATURES.items():
    function = getattr(loaded, name)
    function.argtypes = [ctypes.c_void_p, ctypes.c_void_p, *extra]
    function.restype = None
  return loaded
