"""MuJoCo's C functions for compiled (numba) kernels.

numba cannot call the Python bindings, but it can call C functions by name.
The shared library the bindings load is made known to LLVM
(``llvmlite``'s ``load_library_permanently``, at import) and each function
the kernels call is declared as a numba ``ExternalFunction``, so those
kernels compile once and go into numba's on-disk cache like any other.
Pointers travel as int64 addresses (an ``MjModel``'s or ``MjData``'s
``_address``, ``array.ctypes.data``), which the C calling conventions of the
64-bit platforms MuJoCo supports pass exactly as they pass pointers.
"""

from __future__ import annotations

import glob
import os

import llvmlite.binding
import mujoco
from numba import types


def _library_path():
  folder = os.path.dirname(mujoco.__file__)
  candidates = sorted(glob.glob(os.path.join(folder, "libmujoco.so*"))
                      + glob.glob(os.path.join(folder, "libmujoco*.dylib"))
                      + glob.glob(os.path.join(folder, "mujoco*.dll")))
  if not candidates:
    raise ImportError(f"no MuJoCo shared library next to {mujoco.__file__}")
  return candidates[0]


llvmlite.binding.load_library_permanently(_library_path())

_ADDRESS = types.int64
_MODEL_DATA = types.void(_ADDRESS, _ADDRESS)  # (const mjModel*, mjData*)

mj_step = types.ExternalFunction("mj_step", _MODEL_DATA)
mj_step1 = types.ExternalFunction("mj_step1", _MODEL_DATA)
mj_step2 = types.ExternalFunction("mj_step2", _MODEL_DATA)
mj_kinematics = types.ExternalFunction("mj_kinematics", _MODEL_DATA)
mj_comPos = types.ExternalFunction("mj_comPos", _MODEL_DATA)  # pylint: disable=invalid-name
# (m, d, jacp (3 x nv), jacr (3 x nv), site id)
mj_jacSite = types.ExternalFunction(  # pylint: disable=invalid-name
    "mj_jacSite", types.void(_ADDRESS, _ADDRESS, _ADDRESS, _ADDRESS, types.int32))
