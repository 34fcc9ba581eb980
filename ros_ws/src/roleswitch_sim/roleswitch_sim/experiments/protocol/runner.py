"""Run tasks on a local process pool or a Dask scheduler, keeping runs.jsonl resumable.

Every finished task appends its rows to runs.jsonl in one write (flushed and fsynced), each
row tagged with the task's hash; a killed sweep restarted with the same output dir skips
every task whose rows are all there (a torn last line is dropped). At the end the file is
rewritten in a canonical order (temp file + rename), so the same seed gives the same file
whichever executor ran it and in whatever order tasks finished.
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from roleswitch_robot.files import atomic_path

from ...world.engine_load import warm_engine
from ..provenance.version import engine_version
from .pool import LocalPool, ensure_engine
from .run_row import CELL
from .task import CAMERA_SENSOR_MODELS, Task, run_task

ORDER = CELL + ("training_trials", "seed", "world", "mode")     # the canonical order of runs.jsonl


def task_hash(task: Task) -> str:
    """The resume key of runs.jsonl rows: the task and the engine's behaviour version on
    its map (provenance.version), so a run of an engine that behaves otherwise is not
    taken as done (the random streams come from task.key() alone: the same seed still
    means the same worlds); a task whose robots sense with the camera sensor, also the
    sensor's version for its camera (version.sensor_version: the engine's probe does not
    sense with it)."""
    key = task.key() + "|" + engine_version(task.map, task.choice)
    if task.sensor in CAMERA_SENSOR_MODELS:
        from ..provenance.version import sensor_version
        key += "|" + sensor_version(CAMERA_SENSOR_MODELS[task.sensor])
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def _sort_key(row: dict) -> tuple:
    return tuple((row.get(k) is not None, row.get(k) if row.get(k) is not None else 0) for k in ORDER)


class RunStore:
    """runs.jsonl of one output dir."""

    def __init__(self, out: str | Path) -> None:
        self.path = Path(out) / "runs.jsonl"
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rows: list[dict] = []
        if self.path.exists():
            for n, line in enumerate(self.path.read_text().splitlines(), 1):
                if not line.strip():
                    continue
                try:
                    self.rows.append(json.loads(line))
                except json.JSONDecodeError:
                    print(f"{self.path}:{n}: dropping a torn line (an interrupted write)", flush=True)
        counts: dict[str, int] = {}
        for r in self.rows:
            counts[r.get("task", "")] = counts.get(r.get("task", ""), 0) + 1
        self._counts = counts

    def done(self, task: Task) -> bool:
        return self._counts.get(task_hash(task), 0) >= task.trials * (2 if task.learning else 1)

    def rows_of(self, task: Task) -> list[dict]:
        h = task_hash(task)
        return [r for r in self.rows if r.get("task") == h]

    def add(self, task: Task, rows: Sequence[dict]) -> None:
        h, version = task_hash(task), engine_version(task.map, task.choice)
        rows = [dict(r, engine_version=version, task=h) for r in rows]     # which engine, which task
        with open(self.path, "a") as f:
            f.write("".join(json.dumps(r) + "\n" for r in rows))
            f.flush()
            os.fsync(f.fileno())
        self.rows += rows
        self._counts[h] = self._counts.get(h, 0) + len(rows)

    def rows_in(self, planned: set[str]) -> list[dict]:
        """The rows of the tasks hashed in `planned` (task_hash): a dir may also hold rows of
        other grids, or of an engine that has moved since."""
        return [r for r in self.rows if r.get("task") in planned]

    def keep_only(self, planned: set[str]) -> int:
        """Keep only the rows of the tasks hashed in `planned` (the rest are of another
        engine or another plan: git keeps them); how many rows went. canonicalise writes it."""
        before = len(self.rows)
        self.rows = self.rows_in(planned)
        self._counts = {h: n for h, n in self._counts.items() if h in planned}
        return before - len(self.rows)

    def canonicalise(self) -> None:
        """Drop duplicate rows (a task finished twice) and rewrite in canonical order."""
        seen, uniq = set(), []
        for r in self.rows:
            k = (r.get("task"), r.get("trial"), r.get("mode"))
            if k not in seen:
                seen.add(k)
                uniq.append(r)
        self.rows = sorted(uniq, key=_sort_key)
        with atomic_path(self.path) as tmp, open(tmp, "w") as f:
            f.write("".join(json.dumps(r) + "\n" for r in self.rows))
            f.flush()
            os.fsync(f.fileno())


def _single_threaded_run(task: Task) -> list[dict]:
    """Worker entry: one numba thread per worker process (the pool gives the parallelism)."""
    import numba

    numba.set_num_threads(1)
    return run_task(task)


def _cost(task: Task) -> float:
    """A rough cost, to start the long tasks first (better load balance)."""
    from ...world.maps import load_map
    mines = load_map(task.map).mines_total
    return (task.training_trials + 1) * task.trials * mines * (12 / max(task.team_size, 1)) ** 0.5


def execute(tasks: Iterable[Task], store: RunStore, workers: int = 2, scheduler: str | None = None,
            progress: Callable[[int], None] | None = None, pool=None) -> int:
    """Run every task not already in `store`; returns how many ran now. `pool`: an open
    LocalPool to reuse (one per invocation, so workers load the compiled kernel once)."""
    todo = sorted({t for t in tasks if not store.done(t)}, key=lambda t: (-_cost(t), t.key()))
    if not todo:
        return 0
    if scheduler:
        from distributed import Client, as_completed
        with Client(scheduler, timeout="30s") as client:
            # one worker compiles first; the others then load its cache when they share
            # NUMBA_CACHE_DIR (docs/REPRODUCTION.md: Dask), instead of every worker compiling at once
            client.submit(warm_engine, pure=False).result()
            futures = {client.submit(_single_threaded_run, t, pure=False): t for t in todo}
            for fut in as_completed(futures):
                store.add(futures[fut], fut.result())
                if progress:
                    progress(futures[fut].trials)
        return len(todo)
    ensure_engine()     # compile once, here: the spawned workers then load the cache, never compile at once
    if workers <= 1:
        for t in todo:
            store.add(t, run_task(t))
            if progress:
                progress(t.trials)
        return len(todo)
    own = pool is None
    pool = pool or LocalPool(workers)
    try:
        futures = {pool.submit(_single_threaded_run, t): t for t in todo}
        for fut in cf.as_completed(futures):
            store.add(futures[fut], fut.result())
            if progress:
                progress(futures[fut].trials)
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
    return len(todo)
