"""What a world_sim run leaves behind and starts again from: a training trial's row of the
learning curve, the files of a finished run (summary.json, run.png, the curve), and the
world's checkpoint a resumed training starts from."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from roleswitch_robot import checkpoint
from roleswitch_robot.files import atomic_path

from ..world.picture import TrailRecorder, draw_world
from ..world.run_trace import Trace
from ..world.state import Worlds
from .run_metrics import write_curve
from .trigger_log import TriggerLog, triggers_path


def trial_row(w: Worlds, trial: int, trials: int, role_time: np.ndarray, role_time_at_start: np.ndarray | None,
              names: list[str]) -> tuple[dict, str]:
    """The curve's row of the trial that just ended in world 0, and its log line."""
    c = w.counters(0)
    done_time = role_time - (role_time_at_start if role_time_at_start is not None else 0)
    shares = done_time / done_time.sum(axis=1, keepdims=True).clip(min=1)
    row = {"trial": trial, "episode": trial + 1, "iterations": c["iterations"], "result": c["result"],
           "cleared": c["cleared"], "deaths": c["deaths"], "end": w.end_reason(0),
           "role_shares": shares.round(4).tolist()}
    line = (f"trial {trial + 1}/{trials}: {row['end']} after {c['iterations']} iterations, "
            f"{c['mines_delivered']}/{w.n_mines} mines, {c['deaths']} deaths; roles (F/S/M %) "
            + "; ".join(f"{name} " + "/".join(f"{100 * v:.0f}" for v in shares[i]) for i, name in enumerate(names)))
    return row, line


def write_run(out: Path, summary: dict, w: Worlds, trails: TrailRecorder, curve: list[dict] | None) -> list[str]:
    """summary.json (atomic), run.png and, when training, the curve into `out`; the log lines."""
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
    draw_world(w, out / "run.png", trails=trails.trails())
    lines = [f"wrote {out / 'summary.json'} and {out / 'run.png'}"]
    if curve is not None:
        write_curve(out, curve)
        lines.append(f"wrote the learning curve to {out / 'curve.csv'} and {out / 'curve.png'}")
    return lines


def resume_world(w: Worlds, path, n: int) -> list[dict]:
    """Load the world checkpoint at `path` into world 0 of `w` (its carried random streams);
    the curve so far. A checkpoint of another team size stops the node naming the file."""
    try:
        doc = checkpoint.load_world(path)
        if doc["robots"] != n or len(doc["streams"]) != 2 * n:
            raise checkpoint.CheckpointError(f"{path}: written for {doc['robots']} robots, this world has {n}")
    except checkpoint.CheckpointError as e:
        raise SystemExit(f"world_sim: cannot resume: {e}") from None
    w.set_carried_streams(0, doc["streams"])
    return list(doc["curve"])


def checkpoint_world(folder: str, trial: int, n: int, w: Worlds, curve: list[dict]) -> tuple[str, str]:
    """Write world 0's checkpoint at the start of `trial`; (log level, line)."""
    try:
        return "info", f"checkpoint {checkpoint.save_world(folder, trial, n, w.carried_streams(0), curve)}"
    except OSError as e:
        return "error", f"checkpoint not written: {e}"


def save_trace(trace: Trace, trigger_log: TriggerLog, path: str) -> str:
    """The run's trace and, beside it, its trigger log; the log line."""
    trace.save(path)
    trigger_log.save(triggers_path(path))
    return f"wrote the trace of {len(trace)} iterations to {path}"
