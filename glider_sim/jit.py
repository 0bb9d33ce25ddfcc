"""Compilation of the numerical kernels: ``@njit`` (numba, cached on disk; plain Python without numba).

Numba keys a cached function on its own source file only, so a compiled
caller in one file (the RK4 step in integrate.py, the controller's observer)
would keep running a stale copy of a kernel it calls in another (model.py)
after an edit or an upgrade. Here every compiled function of the project is
cached in one directory named by a hash of all the project's source files
that hold compiled code (those with ``@njit``): a change to any of them
recompiles them all, once (and the caches of older sources are removed).
"""
from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

PACKAGES = ("glider_sim", "glider_control", "glider_estimation")
_ROOT = Path(__file__).resolve().parent.parent


def cache_dir(root: Path = _ROOT) -> str:
    """``<root>/glider_sim/__pycache__/numba-<hash of the sources with compiled code>``."""
    digest = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((root / package).glob("*.py")):
            text = path.read_bytes()
            if b"@njit" in text:
                digest.update(f"{package}/{path.name}".encode() + b"\0" + text)
    return str(root / "glider_sim" / "__pycache__" / f"numba-{digest.hexdigest()[:16]}")


try:
    import numba
except ImportError:                   # plain Python (test_jit.py runs the model so)
    COMPILED = False

    def njit(func):
        """Without numba: the function itself (correct, about a hundred times slower)."""
        return func
else:
    COMPILED = True
    CACHE_DIR = cache_dir()
    for stale in Path(CACHE_DIR).parent.glob("numba-*"):      # compiled from sources that have changed since
        if str(stale) != CACHE_DIR:
            shutil.rmtree(stale, ignore_errors=True)

    def njit(func):
        """``numba.njit(cache=True)`` with the project's cache directory (read when decorating)."""
        previous = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = CACHE_DIR
        try:
            return numba.njit(cache=True)(func)
        finally:
            numba.config.CACHE_DIR = previous
