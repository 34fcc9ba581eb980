"""compile_profile: where numba's compile time goes, per function (numba's compile events).

    NUMBA_CACHE_DIR=/tmp/cold python -m roleswitch_sim.tools.compile_profile roleswitch_sim.tools.warmup --engine

Runs the given module as `python -m MODULE ARGS...` would, with a listener on numba's
"numba:compile" events, and prints per compiled function its self time (its own compile,
without the functions it triggered), its total and how often it was compiled, most
expensive first; then, for the three costliest, the time in each of numba's own compiler
passes (inlining, SSA, typing, lowering...). Use an empty NUMBA_CACHE_DIR: a function loaded
from the cache is not compiled. (docs/PERFORMANCE.md §5 was measured this way.)
"""
from __future__ import annotations

import runpy
import sys
import time

from numba.core import event


class CompileTimes(event.Listener):
    """Nested compile events -> (name, total s, self s) rows."""

    def __init__(self) -> None:
        self.stack: list[list] = []
        self.rows: list[tuple[str, float, float]] = []
        self.dispatchers: dict[str, object] = {}

    def on_start(self, ev) -> None:
        d = ev.data["dispatcher"]
        f = d.py_func
        self.dispatchers[f"{f.__module__}.{f.__qualname__}"] = d
        self.stack.append([f"{f.__module__}.{f.__qualname__}", time.perf_counter(), 0.0])

    def on_end(self, ev) -> None:
        name, t0, children = self.stack.pop()
        total = time.perf_counter() - t0
        if self.stack:
            self.stack[-1][2] += total
        self.rows.append((name, total, total - children))

    def table(self, top: int = 25) -> str:
        agg: dict[str, list] = {}
        for name, total, own in self.rows:
            a = agg.setdefault(name, [0, 0.0, 0.0])
            a[0] += 1
            a[1] = max(a[1], total)
            a[2] += own
        lines = [f"{'self s':>8} {'total s':>8} {'n':>3}  function"]
        for name, (n, total, own) in sorted(agg.items(), key=lambda kv: -kv[1][2])[:top]:
            lines.append(f"{own:8.1f} {total:8.1f} {n:3d}  {name}")
        return "\n".join(lines)

    def passes(self, top: int = 3, per: int = 6) -> str:
        """numba's own compiler passes (each overload's metadata["pipeline_times"]) of the
        `top` functions with the most self time: where inside numba their compile went."""
        own: dict[str, float] = {}
        for name, _, t in self.rows:
            own[name] = own.get(name, 0.0) + t
        lines = []
        for name in sorted(own, key=lambda n: -own[n])[:top]:
            times: dict[str, float] = {}
            for cres in getattr(self.dispatchers.get(name), "overloads", {}).values():
                for pipeline in (cres.metadata or {}).get("pipeline_times", {}).values():
                    for pass_name, t in pipeline.items():
                        times[pass_name] = times.get(pass_name, 0.0) + t.run
            if times:
                lines.append(f"# {name}: numba's passes {sum(times.values()):.1f} s, of which")
                lines += [f"{t:8.1f}  {n}" for n, t in sorted(times.items(), key=lambda kv: -kv[1])[:per]]
        return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0].startswith("-"):
        print("usage: python -m roleswitch_sim.tools.compile_profile MODULE [ARGS...]", file=sys.stderr)
        return 2
    listener = CompileTimes()
    event.register("numba:compile", listener)
    module, sys.argv = argv[0], argv
    t0 = time.perf_counter()
    code = 0
    try:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        event.unregister("numba:compile", listener)
        print(f"\n# compile_profile: {module} took {time.perf_counter() - t0:.1f} s wall", file=sys.stderr)
        print(listener.table(), file=sys.stderr)
        print(listener.passes(), file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
