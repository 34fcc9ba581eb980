"""The compile set-up: what numba needs before this project's compiled code runs, made
explicitly, once per process, by whoever runs that code first — the nodes (warm_kernels),
the engine (Worlds, warm_engine), the tools and the tests. It switches on the on-disk
cache of every compiled function (core.jit: a folder per source hash under
NUMBA_CACHE_DIR, default ~/.cache/roleswitch-numba) and numba's inliner without its
thrown-away copies (numba_inliner). Importing a module of this project changes nothing of
numba's; a function run before the set-up is compiled the same way, only not cached.
"""
from __future__ import annotations

import os
from pathlib import Path

from .core import jit
from .numba_inliner import spare_copies


def cache_base() -> str:
    """Where the compiled code is cached: $NUMBA_CACHE_DIR, else ~/.cache/roleswitch-numba."""
    return os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "roleswitch-numba")


def set_up() -> None:
    """Make the compile set-up (idempotent; cheap after the first call)."""
    spare_copies()
    jit.enable_caching(cache_base())
