"""numba's on-disk cache, made stale by a change anywhere in the package.

numba keys a cached kernel to its own file's modification time and size.
A kernel that calls a kernel of another module, or reads a module-level
constant of one (both are frozen into its machine code), therefore keeps
its old code after that other module changes: a stale result and no error.

Every graspsuite module that compiles a kernel imports this one before it
defines any. Kernels in files under a stamped root then carry, besides
numba's own stamp, a digest of every Python source under that root, so an
edit anywhere in the package recompiles its kernels once (`stamp_package`).
Where the kernels' cache lives is numba's choice as before: ``NUMBA_CACHE_DIR``
where set, else ``__pycache__`` beside the source, else the user-wide cache.
"""

from __future__ import annotations

import hashlib
import os

from numba.core import caching

_stamped_roots: dict[str, str | None] = {}  # root -> digest (computed on first use)


def source_digest(root: str) -> str:
  """SHA-1 over the relative paths and contents of the ``*.py`` files under root."""
  digest = hashlib.sha1()
  for folder, subfolders, files in os.walk(root):
    subfolders[:] = sorted(name for name in subfolders if name != "__pycache__")
    for name in sorted(files):
      if name.endswith(".py"):
        path = os.path.join(folder, name)
        digest.update(os.path.relpath(path, root).encode())
        with open(path, "rb") as source:
          digest.update(source.read())
  return digest.hexdigest()


def _root_of(py_file: str) -> str | None:
  path = os.path.abspath(py_file)
  for root in _stamped_roots:
    if path.startswith(root + os.sep):
      return root
  return None


class _PackageStamped:
  """A locator mix-in: only for files under a stamped root, stamped with its digest."""

  @classmethod
  def from_function(cls, py_func, py_file):
    root = _root_of(py_file)
    if root is None:
      return None
    locator = super().from_function(py_func, py_file)
    if locator is not None:
      locator._stamped_root = root
    return locator

  def get_source_stamp(self):
    root = self._stamped_root
    if _stamped_roots[root] is None:
      _stamped_roots[root] = source_digest(root)
    return (super().get_source_stamp(), _stamped_roots[root])


class PackageUserProvidedLocator(_PackageStamped, caching.UserProvidedCacheLocator):
  """``NUMBA_CACHE_DIR``, where set."""


class PackageInTreeLocator(_PackageStamped, caching.InTreeCacheLocator):
  """``__pycache__`` beside the source."""


class PackageUserWideLocator(_PackageStamped, caching.UserWideCacheLocator):
  """The user-wide cache, where ``__pycache__`` is not writable."""


PACKAGE_LOCATORS = (PackageUserProvidedLocator, PackageInTreeLocator, PackageUserWideLocator)


def stamp_package(root: str) -> None:
  """Stamps the cached kernels of every file under root with root's source digest.

  numba tries its locators in order and takes the first that accepts a
  function; these accept only files under a stamped root, so every other
  package's kernels are cached exactly as before.
  """
  _stamped_roots.setdefault(os.path.abspath(root), None)
  locators = caching.CacheImpl._locator_classes  # pylint: disable=protected-access
  if locators[:len(PACKAGE_LOCATORS)] != list(PACKAGE_LOCATORS):
    locators[:0] = PACKAGE_LOCATORS


stamp_package(os.path.dirname(os.path.abspath(__file__)))
