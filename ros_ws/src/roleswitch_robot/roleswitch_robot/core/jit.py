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


def set_cache_scope(*sources: str | Path) -> None:
    """Cache the functions decorated from now on under a hash of the core and of
    `sources` (files, or folders of .py files): call it before decorating functions
    that call into those files. Name only files with compiled code, so that editing
    plain Python beside them does not cost a recompile."""
    numba.config.CACHE_DIR = os.path.join(_BASE, source_hash(_CORE_DIR, *sources)[:16])


set_cache_scope()


def _inline_without_copies() -> bool:
    """Spare numba's inliner two deep copies of IR it throws away (compile time only).

    For every call to an `inline="always"` function numba (0.68) builds the callee's IR
    afresh (`InlineWorker.inline_function` runs its front end for that call site), then
    `inline_ir` deep-copies it twice: once to splice in, once more as an "unmutated"
    original that both of its callers discard. The fresh IR is referenced nowhere else,
    so neither copy protects anything; they were most of the engine's cold compile
    (docs/PERFORMANCE.md §5: 61 % of it in `copy_ir`). While `inline_function` runs, the
    `copy` module that `inline_ir` sees hands back what it is given. Applied only to the
    numba this project pins and only if `inline_ir` still makes the copies; the cached
    machine code is the same either way (tests/test_robot_core.py checks it).
    ROLESWITCH_NUMBA_COPIES=1 leaves numba as it is."""
    import copy
    import inspect

    from numba.core import inline_closurecall as icc
    if os.environ.get("ROLESWITCH_NUMBA_COPIES") == "1" or numba.__version__ != "0.68.1":
        return False
    if "callee_ir_original = copy_ir(callee_ir)" not in inspect.getsource(icc.InlineWorker.inline_ir):
        return False

    class _Uncopied:
        def __getattr__(self, name: str):
            return getattr(copy, name)

        @staticmethod
        def deepcopy(x, memo=None):
            return x

    uncopied, fresh_ir_inline = _Uncopied(), icc.InlineWorker.inline_function

    def inline_function(self, *args, **kwargs):
        before, icc.copy = icc.copy, uncopied          # nested inlining restores its caller's
        try:
            return fresh_ir_inline(self, *args, **kwargs)
        finally:
            icc.copy = before
    inline_function.__wrapped__ = fresh_ir_inline
    icc.InlineWorker.inline_function = inline_function
    return True


INLINE_WITHOUT_COPIES = _inline_without_copies()

# fastmath stays off: it would let the compiler reorder float sums and break bit-for-bit
# reproducibility.
#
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
njit = numba.njit(cache=True, nogil=True, inline="always")
njit_once = numba.njit(cache=True, nogil=True, _nrt=False)
