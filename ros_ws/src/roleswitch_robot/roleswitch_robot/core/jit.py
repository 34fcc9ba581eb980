"""numba settings for the core: compiled with an on-disk cache.

numba keys a cached function on its own file only, not on the functions it calls from
other files: an edit to, say, schemas.py would leave a stale compiled robot_step in the
cache. So the cache lives in a folder named after a hash of every core source file
(NUMBA_CACHE_DIR/<hash>): any change to the core starts a fresh cache. Code outside the
core that compiles callers of other files widens the hash with `set_cache_scope`.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_CORE_DIR = Path(__file__).resolve().parent
_BASE = os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "roleswitch-numba")


def set_cache_scope(*sources: str | Path) -> None:
    """Cache the functions decorated from now on under a hash of the core and of
    `sources` (files, or folders of .py files): call it before decorating functions
    that call into those files. Name only files with compiled code, so that editing
    plain Python beside them does not cost a recompile."""
    h = hashlib.sha256()
    for src in (_CORE_DIR, *sources):
        src = Path(src).resolve()
        for p in (sorted(src.glob("*.py")) if src.is_dir() else [src]):
            h.update(p.name.encode())
            h.update(p.read_bytes())
    numba.config.CACHE_DIR = os.path.join(_BASE, h.hexdigest()[:16])


set_cache_scope()

# fastmath stays off: it would let the compiler reorder float sums and break bit-for-bit
# reproducibility. inline="always" lets LLVM see through the many small array-taking
# helpers (it removes their reference counting), which measured ~1.5x faster.
njit = numba.njit(cache=True, nogil=True, inline="always")
