"""The decorators of the core's compiled functions, and where each one's compiled code is
cached.

numba keys a cached function on its own file only, not on the functions it calls from
other files: an edit to, say, schemas.py would leave a stale compiled robot_step in the
cache. So a function is cached in a folder named after a hash of every core source file
and of the files its decorators name (`scoped`): any change to them starts a fresh cache.
Decorating changes nothing of numba's: a function is registered here, and its on-disk
cache is switched on by the compile set-up (roleswitch_robot.compile_setup.set_up), which
whoever runs the compiled code calls first.
"""
from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numba

CORE_DIR = Path(__file__).resolve().parent
_uncached: list[tuple[object, tuple[Path, ...]]] = []   # decorated before the set-up: (dispatcher, scope)
_cache_base: list[str] = []                              # the set-up's cache folder, once it is made


def source_hash(*sources: str | Path, pattern: str = "*.py") -> str:
    """SHA-256 (hex) over the names and bytes of `sources`: files, or folders (their
    files matching `pattern`, sorted)."""
    h = hashlib.sha256()
    for src in sources:
        src = Path(src).resolve()
        for p in (sorted(src.glob(pattern)) if src.is_dir() else [src]):
            h.update(p.name.encode())
            h.update(p.read_bytes())
    return h.hexdigest()


@functools.cache
def _scope_hash(scope: tuple[Path, ...]) -> str:
    return source_hash(CORE_DIR, *scope)[:16]


def cache_folder(base: str, scope: tuple[Path, ...] = ()) -> str:
    """The folder under `base` of the functions decorated with scope `scope`."""
    return os.path.join(base, _scope_hash(tuple(Path(s).resolve() for s in scope)))


def _enable(dispatcher, scope: tuple[Path, ...]) -> None:
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = cache_folder(_cache_base[0], scope)   # numba's locator reads it here, once
    try:
        dispatcher.enable_caching()
    finally:
        numba.config.CACHE_DIR = before


def enable_caching(base: str) -> int:
    """Cache every function decorated so far, and each one decorated from now on, under
    `base` (the first call's base holds for the process); how many were switched on now."""
    if not _cache_base:
        _cache_base.append(base)
    n = len(_uncached)
    while _uncached:
        _enable(*_uncached.pop())
    return n


def scoped(*sources: str | Path) -> tuple[Callable, Callable]:
    """(njit, njit_once) whose cache is also keyed on `sources` (files with compiled code
    that the decorated functions call): editing plain Python beside them costs no compile."""
    scope = tuple(Path(s).resolve() for s in sources)

    def decorator(**options) -> Callable:
        def decorate(f):
            d = numba.njit(f, **options)
            if not hasattr(d, "enable_caching"):      # NUMBA_DISABLE_JIT: the plain function
                return d
            if _cache_base:
                _enable(d, scope)
            else:
                _uncached.append((d, scope))
            return d
        return decorate
    # fastmath stays off: it would let the compiler reorder float sums and break
    # bit-for-bit reproducibility.
    return decorator(nogil=True, inline="always"), decorator(nogil=True, _nrt=False)


# Two decorators. numba's own inlining (inline="always") copies a function's IR into
# every caller before typing: it lets LLVM optimise across the many small array-taking
# helpers and spares each call its reference counting (with none of it the engine ran 4x
# slower). Inlined all the way up into the parallel loop, though, the engine was one huge
# function: ~7 min and ~5.6 GB to compile (docs/PERFORMANCE.md, compile time). So:
# - `njit`: inlined into its callers: the small helpers (the default);
# - `njit_once`: compiled once and called, for a big block run once per world and
#   iteration (world_iteration) or per robot and iteration (fsa.role_step). It is
#   compiled without numba's reference counting
#   (_nrt=False): it allocates nothing, and the incref/decref of every array slice in
#   it (free inside a parallel loop's body, where arrays carry no reference count) would
#   otherwise cost 60 % of its time. numba refuses to compile it if it ever allocates.
njit, njit_once = scoped()
