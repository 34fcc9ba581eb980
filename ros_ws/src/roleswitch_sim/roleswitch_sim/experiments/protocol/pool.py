"""The protocol's local process pool, and loading the compiled engine before work starts.

A spawned worker inherits nothing of its parent; it ends itself when the parent dies (a
`kill -9` of `experiments` leaves no orphan) or when the pool is stopped (an interrupted
protocol), and the engine is compiled once, in the parent, before the workers load it.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from collections.abc import Callable


def _exit_with_parent(parent_pid: int, stop) -> None:
    """Pool worker start-up: end this worker when the process that started it is gone (a
    `kill -9` of `experiments` must not leave workers behind as orphans) or when the pool
    is stopped (LocalPool.stop)."""
    import threading

    def watch() -> None:
        while os.getppid() == parent_pid and not stop.wait(1.0):
            pass
        os._exit(3)
    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


class LocalPool(cf.ProcessPoolExecutor):
    """A process pool of single-threaded workers (spawned: no state inherited from the
    parent), each ending itself within a second when the parent dies or `stop()` is called."""

    def __init__(self, workers: int) -> None:
        context = mp.get_context("spawn")
        self._stop = context.Event()
        super().__init__(max_workers=workers, mp_context=context, initializer=_exit_with_parent,
                         initargs=(os.getpid(), self._stop))

    def stop(self) -> None:
        """End the workers within a second, mid-task (an interrupted protocol: what finished
        is saved, what ran is redone on resume), and drop the queued tasks."""
        self._stop.set()
        self.shutdown(wait=False, cancel_futures=True)


def ensure_engine(say: Callable[[str], None] = print) -> None:
    """Load the compiled engine in this process unless it is loaded, compiling it first on a
    cold cache, and say so: a cold compile takes minutes and shows no progress."""
    from ...world.engine_load import COLD_ENGINE, engine_loaded, warm_engine
    if engine_loaded():
        return
    say(f"engine: loading from the numba cache, or compiling it (a cold cache: {COLD_ENGINE}, once per machine)")
    say(f"engine: ready in {warm_engine():.1f} s")

