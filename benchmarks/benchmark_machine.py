"""The machine a benchmark ran on, for the first line of its output.

Rates and even ratios differ between CPUs (the physics limit, the cost of a
compiled kernel against the Python around it), so every benchmark prints
this header and docs/performance.md quotes it with each figure.
"""

from __future__ import annotations

import os
import pathlib
import platform


def cpu_model():
  """The CPU's model name (from /proc/cpuinfo where there is one)."""
  cpuinfo = pathlib.Path("/proc/cpuinfo")
  if cpuinfo.exists():
    for line in cpuinfo.read_text().splitlines():
      if line.startswith("model name"):
        return line.split(":", 1)[1].strip()
  return platform.processor() or platform.machine()


def vector_extensions():
  """The widest SIMD extensions the CPU reports (avx512f, avx2, fma), if any."""
  cpuinfo = pathlib.Path("/proc/cpuinfo")
  if not cpuinfo.exists():
    return []
  flags = set()
  for line in cpuinfo.read_text().splitlines():
    if line.startswith("flags"):
      flags = set(line.split(":", 1)[1].split())
      break
  return [flag for flag in ("avx512f", "avx2", "fma") if flag in flags]


def header():
  """One line: the CPU model, its cores available to this process, its SIMD extensions."""
  cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
  extensions = ", ".join(vector_extensions()) or "no AVX2"
  return f"machine: {cpu_model()}, {cores} cores ({extensions}), Python {platform.python_version()}"
