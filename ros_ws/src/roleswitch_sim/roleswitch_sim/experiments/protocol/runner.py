"""Run tasks on a local process pool or a Dask scheduler, keeping runs.jsonl resumable.

Every finished task appends its rows to runs.jsonl in one write (flushed and fsynced), each
row tagged with the task's hash; a killed sweep restarted with the same output dir skips
every task whose rows are all there (a torn last line is dropped). At the end the file is
rewritten in a canonical order (temp file + rename), so the same seed gives the same file
whichever executor ran it and in whatever order tasks finished.
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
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


def _run_identity(task: Task) -> str:
    """What decides one world's runs of a task: everything but its label (`tag`) and which
    worlds it holds. A world's random streams are keyed by (seed, world id) alone
    (world.state), so world w of one task is world w of any task of the same identity."""
    return task_hash(dataclasses.replace(task, tag="", trials=1, first_world=0))


def earlier_runs(store: RunStore, earlier: Sequence[Task]) -> dict[tuple, dict]:
    """The finished `earlier` tasks' rows by (experiment, run identity, world, mode): what a
    later task of the same identity may reuse."""
    out: dict[tuple, dict] = {}
    for e in earlier:
        if store.done(e):
            ident = (e.experiment, _run_identity(e))
            out.update({(*ident, r["world"], r["mode"]): r for r in store.rows_of(e)})
    return out


def reuse_prefix(task: Task, found: dict[tuple, dict]) -> tuple[list[dict], Task | None]:
    """The rows of `task`'s first worlds that `found` (earlier_runs) holds for its run
    identity (tuning's stage 2 replays stage 1's worlds, stage 3 stage 2's), relabelled as
    `task`'s and costing nothing (`wall_s` 0), and the task of its remaining worlds (None:
    every world is reused)."""
    ident, modes = (task.experiment, _run_identity(task)), ("learning", "greedy") if task.learning else (None,)
    n = 0
    while n < task.trials and all((*ident, task.first_world + n, m) in found for m in modes):
        n += 1
    rows = [dict(found[(*ident, task.first_world + k, m)], experiment=task.experiment, tag=task.tag or None,
                 trial=k, wall_s=0.0) for m in modes for k in range(n)]
    rest = None if n == task.trials else dataclasses.replace(task, first_world=task.first_world + n,
                                                             trials=task.trials - n)
    return rows, rest


def _shifted(rows: Sequence[dict], offset: int) -> list[dict]:
    """A remaining-worlds task's rows as its parent's: trial counts from the parent's first world."""
    return [dict(r, trial=r["trial"] + offset) for r in rows]


def execute(tasks: Iterable[Task], store: RunStore, workers: int = 2, scheduler: str | None = None,
            progress: Callable[[int], None] | None = None, pool=None, earlier: Sequence[Task] = ()) -> int:
    """Run every task not already in `store`; returns how many ran now. `pool`: an open
    LocalPool to reuse (one per invocation, so workers load the compiled kernel once).
    `earlier`: finished tasks whose worlds a task may reuse (reuse_prefix) instead of
    running them again; a task's reused rows are stored with its new ones, in one write."""
    todo = sorted({t for t in tasks if not store.done(t)}, key=Task.key)
    if not todo:
        return 0
    found = earlier_runs(store, earlier) if earlier else {}
    parts = {t: reuse_prefix(t, found) for t in todo}
    reused_worlds = sum(t.trials - (rest.trials if rest else 0) for t, (_, rest) in parts.items())
    if reused_worlds:
        print(f"{reused_worlds} of {sum(t.trials for t in todo)} worlds already run by an earlier stage: reused",
              flush=True)
    for t, (reused, rest) in parts.items():
        if rest is None:
            store.add(t, reused)
            if progress:
                progress(t.trials)
    todo = sorted((t for t in todo if parts[t][1] is not None), key=lambda t: (-_cost(parts[t][1]), t.key()))
    return _dispatch(todo, parts, store, workers, scheduler, progress, pool)


def _dispatch(todo: list[Task], parts: dict, store: RunStore, workers: int, scheduler: str | None,
              progress: Callable[[int], None] | None, pool) -> int:
    """Run each task's remaining worlds (parts[t][1]) and store them with its reused rows."""
    def finish(t: Task, rows: Sequence[dict]) -> None:
        reused, rest = parts[t]
        store.add(t, reused + _shifted(rows, rest.first_world - t.first_world))
        if progress:
            progress(t.trials)

    if not todo:
        return 0
    if scheduler:
        from distributed import Client, as_completed
        with Client(scheduler, timeout="30s") as client:
            # one worker compiles first; the others then load its cache when they share
            # NUMBA_CACHE_DIR (docs/REPRODUCTION.md: Dask), instead of every worker compiling at once
            client.submit(warm_engine, pure=False).result()
            futures = {client.submit(_single_threaded_run, parts[t][1], pure=False): t for t in todo}
            for fut in as_completed(futures):
                finish(futures[fut], fut.result())
        return len(todo)
    ensure_engine()     # compile once, here: the spawned workers then load the cache, never compile at once
    if workers <= 1:
        for t in todo:
            finish(t, run_task(parts[t][1]))
        return len(todo)
    own = pool is None
    pool = pool or LocalPool(workers)
    try:
        futures = {pool.submit(_single_threaded_run, parts[t][1]): t for t in todo}
        for fut in cf.as_completed(futures):
            finish(futures[fut], fut.result())
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
    return len(todo)
