"""numba settings for the core: compiled with an on-disk cache.

numba keys a cached function on its own file only, not on the functions it calls from
other files: an edit to, say, schemas.py would leave a stale compiled robot_step in the
cache. So the cache lives in a folder named after a hash of every core source file
(NUMBA_CACHE_DIR/<hash>): any change to the core starts a fresh cache.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _core_digest() -> str:
    h = hashlib.sha256()
    for p in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


_base = os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "roleswitch-numba")
numba.config.CACHE_DIR = os.path.join(_base, _core_digest())

# fastmath stays off: it would let the compiler reorder float sums and break bit-for-bit
# reproducibility. inline="always" lets LLVM see through the many small array-taking
# helpers (it removes their reference counting), which measured ~1.5x faster.
njit = numba.njit(cache=True, nogil=True, inline="always")
