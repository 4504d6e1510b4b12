"""The kernels' on-disk cache goes stale with any change of the package's sources."""

import importlib
import os
import subprocess
import sys
import textwrap

import numba

from graspsuite import numba_cache
from tests.conftest import _KERNEL, ROOT

_CALLEE = "import numba\n\nSCALE = {scale}\n\n\n@numba.njit(cache=True)\ndef scale(x):\n  return SCALE * x\n"
_CALLER = textwrap.dedent("""\
    import numba

    import callee


    @numba.njit(cache=True)
    def doubled_scale(x):
      return 2 * callee.scale(x)
    """)
_RUN = textwrap.dedent("""\
    import sys
    if sys.argv[1] == "stamped":
      from graspsuite import numba_cache
      numba_cache.stamp_package(sys.argv[2])
    sys.path.insert(0, sys.argv[2])
    import caller
    print(caller.doubled_scale(1.0))
    """)


def _caller_result(package, stamped):
  environment = dict(os.environ, PYTHONPATH=str(ROOT))
  environment.pop("NUMBA_CACHE_DIR", None)
  output = subprocess.run([sys.executable, "-c", _RUN, "stamped" if stamped else "plain",
                           str(package)], env=environment, capture_output=True, text=True,
                          check=True).stdout
  return float(output)


def _edit_callee(package, scale):
  """Rewrites callee.py's constant keeping its size and modification time: the
  caller's own file, the only one numba stamps its kernel with, is untouched."""
  path = package / "callee.py"
  stat = path.stat()
  path.write_text(_CALLEE.format(scale=scale))
  os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def _package(root):
  root.mkdir()
  (root / "callee.py").write_text(_CALLEE.format(scale=3))
  (root / "caller.py").write_text(_CALLER)
  return root


def test_a_callee_edit_recompiles_the_caller_where_the_package_is_stamped(tmp_path):
  stamped = _package(tmp_path / "stamped")
  assert _caller_result(stamped, stamped=True) == 6.0  # compiled, into the cache
  assert _caller_result(stamped, stamped=True) == 6.0  # from the cache
  _edit_callee(stamped, 5)
  assert _caller_result(stamped, stamped=True) == 10.0


def test_numba_alone_keeps_the_callers_stale_code(tmp_path):
  """The gap the stamp closes, shown on the same two files without it."""
  plain = _package(tmp_path / "plain")
  assert _caller_result(plain, stamped=False) == 6.0
  _edit_callee(plain, 5)
  assert _caller_result(plain, stamped=False) == 6.0


def test_the_digest_follows_every_python_source_and_nothing_else(tmp_path):
  package = _package(tmp_path / "package")
  (package / "__pycache__").mkdir()
  digest = numba_cache.source_digest(package)
  (package / "__pycache__" / "caller.nbi").write_bytes(b"index")
  (package / "notes.txt").write_text("not source")
  assert numba_cache.source_digest(package) == digest
  _edit_callee(package, 5)
  assert numba_cache.source_digest(package) != digest


def test_every_cached_kernel_of_the_project_carries_the_package_stamp():
  kernels = 0
  for source in sorted([*ROOT.glob("graspsuite/**/*.py"), *ROOT.glob("agents/**/*.py")]):
    names = _KERNEL.findall(source.read_text())
    if not names:
      continue
    module = importlib.import_module(".".join(source.relative_to(ROOT).with_suffix("").parts))
    for name in names:
      kernel = getattr(module, name)
      assert isinstance(kernel, numba.core.registry.CPUDispatcher), name
      locator = kernel._cache._impl.locator  # pylint: disable=protected-access
      assert isinstance(locator, numba_cache.PACKAGE_LOCATORS), f"{source.name}: {name}"
      kernels += 1
  assert kernels >= 40
