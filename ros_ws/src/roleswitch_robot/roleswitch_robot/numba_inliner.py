"""numba's inliner without the two deep copies of IR it throws away (compile time only).

For every call to an `inline="always"` function numba (0.68) builds the callee's IR
afresh (`InlineWorker.inline_function` runs its front end for that call site), then
`inline_ir` deep-copies it twice: once to splice in, once more as an "unmutated"
original that both of its callers discard. The fresh IR is referenced nowhere else, so
neither copy protects anything; they were most of the engine's cold compile
(docs/PERFORMANCE.md §5: 61 % of it in `copy_ir`). While `inline_function` runs, the
`copy` module that `inline_ir` sees hands back what it is given. `spare_copies` applies
it to the numba this project pins, and only if `inline_ir` still makes the copies; the
cached machine code is the same either way (tests/test_robot_core.py checks it).
ROLESWITCH_NUMBA_COPIES=1 leaves numba as it is. The compile set-up calls it
(compile_setup.set_up); importing this module changes nothing.
"""
from __future__ import annotations

import copy
import inspect
import os

PINNED = "0.68.1"
_applied: list[bool] = []       # the outcome, once decided in this process


class _Uncopied:
    """The `copy` module, but deepcopy returns what it is given."""

    def __getattr__(self, name: str):
        return getattr(copy, name)

    @staticmethod
    def deepcopy(x, memo=None):
        return x


def spare_copies() -> bool:
    """Change numba's inliner as above, once per process; whether it is changed."""
    if _applied:
        return _applied[0]
    import numba
    from numba.core import inline_closurecall as icc
    ok = (os.environ.get("ROLESWITCH_NUMBA_COPIES") != "1" and numba.__version__ == PINNED
          and "callee_ir_original = copy_ir(callee_ir)" in inspect.getsource(icc.InlineWorker.inline_ir))
    if ok:
        uncopied, fresh_ir_inline = _Uncopied(), icc.InlineWorker.inline_function

        def inline_function(self, *args, **kwargs):
            before, icc.copy = icc.copy, uncopied          # nested inlining restores its caller's
            try:
                return fresh_ir_inline(self, *args, **kwargs)
            finally:
                icc.copy = before
        inline_function.__wrapped__ = fresh_ir_inline
        icc.InlineWorker.inline_function = inline_function
    _applied.append(ok)
    return ok


def applied() -> bool:
    """Whether spare_copies changed numba in this process (False before it is called)."""
    return bool(_applied and _applied[0])
