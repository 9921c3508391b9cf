"""Compilation of the hot kernels with numba, cached on disk under a content-keyed folder.

``@kernel`` compiles a function written in the numba-compatible subset of Python (scalar
loops over numpy arrays, math, tuples) with ``numba.njit``. The same source runs uncompiled
when numba is missing or ``NUMBA_DISABLE_JIT=1`` (debugging; about 100x slower).

Numba's own cache sits next to the source file (``__pycache__``) or under a folder derived
from the source's path. An FMU extracts its vendored copy of this package into a fresh
temporary folder on every run, so either would miss every time and each run would compile
again (measured: docs/performance.md). Kernel sources are therefore cached in
``$EHST_NUMBA_CACHE`` (default ``~/.cache/ehst/numba``) under ``<file stem>-<sha256 of the
module name and the file>``: every extraction of the same FMU (its vendored package name is
derived from the sources) finds the code compiled by the first, and a changed source gets a
new folder. (The module name is in the key because numba's cached code re-imports its
module when it is loaded.) numba checks its version and the CPU in its index itself.
If that folder is not writable, numba's default locations are used (a compile per run).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

try:
    import numba
except ImportError:  # the kernels then run as plain Python (slow, same results)
    numba = None

#: absolute paths of the source files whose kernels this copy of the module compiled
_KERNEL_FILES: set[str] = set()


def cache_root() -> Path:
    """Folder of the compiled kernels: $EHST_NUMBA_CACHE, else ~/.cache/ehst/numba."""
    root = os.environ.get("EHST_NUMBA_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "ehst" / "numba"


def _install_locator() -> None:
    """Put a content-keyed cache locator first in numba's list (for our files only)."""
    try:
        from numba.core import caching

        base = (caching._SourceFileBackedLocatorMixin, caching._CacheLocator)
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # 0.6x: _CacheImpl
        locators = impl._locator_classes
    except (ImportError, AttributeError):  # numba's internals moved: default caching
        return

    class ContentKeyedLocator(*base):
        """Cache folder <root>/<stem>-<sha256 of module name and source> (our files only)."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            # numba's cached code names its module (it re-imports it when loading): the
            # module name is part of the key; an FMU's vendored package name is stable
            digest = hashlib.sha256(py_func.__module__.encode() + b"\0"
                                    + Path(py_file).read_bytes()).hexdigest()[:20]
            self._cache_path = str(cache_root() / f"{Path(py_file).stem}-{digest}")

        def get_cache_path(self):
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.abspath(py_file) not in _KERNEL_FILES:
                return None
            return super().from_function(py_func, py_file)

    locators.insert(0, ContentKeyedLocator)


if numba is not None:
    _install_locator()


def kernel(function):
    """``numba.njit(cache=True)`` with numpy's float error model; identity without numba."""
    if numba is None:
        return function
    _KERNEL_FILES.add(os.path.abspath(function.__code__.co_filename))
    return numba.njit(cache=True, error_model="numpy")(function)


def compiled() -> bool:
    """True when @kernel functions are compiled (numba importable and JIT enabled)."""
    return numba is not None and not numba.config.DISABLE_JIT
