"""What a world_sim run measures (no ROS here): answer latency, missed deadlines, time in
each role, and a digest of every iteration's world state (one seed, one digest), turned
into the run's summary.json."""
from __future__ import annotations

import numpy as np

from roleswitch_robot.core.roles import ROLES

from ..world.run_trace import RunDigest
from ..world.state import Worlds


class RunMetrics:
    def __init__(self, n_robots: int) -> None:
        self.latencies: list[float] = []    # [s] an iteration's sensors sent -> a robot's answer to it
        self.missed = 0                     # realtime: answers not there at the next step
        self.late = 0                       # ... of which came later (the rest never came: lost frames)
        self.role_time = np.zeros((n_robots, len(ROLES)))
        self.digest = RunDigest()
        # realtime: who falls behind, and where the period goes
        self.missed_by_robot = np.zeros(n_robots, np.int64)
        self.latency_by_robot: list[list[float]] = [[] for _ in range(n_robots)]
        self.step_s: list[float] = []       # [s] world_sim's own work per step (rules, render, publish)
        self.window_missed = np.zeros(n_robots, np.int64)   # since the last behind() report
        self.window_steps = 0

    def answer(self, k: int, current: int, latency: float, realtime: bool, robot: int | None = None) -> None:
        """A robot answered iteration k while the world is at `current` (running, not
        starting up), `latency` s after that iteration's sensors were first sent."""
        if k < current and realtime:
            self.late += 1
        if k == current:
            self.latencies.append(latency)
            if robot is not None:
                self.latency_by_robot[robot].append(latency)

    def missed_robots(self, robots: list[int]) -> None:
        """Realtime: these robots had no fresh answer at this step."""
        for i in robots:
            self.missed_by_robot[i] += 1
            self.window_missed[i] += 1

    def world_step(self, seconds: float) -> None:
        self.step_s.append(seconds)
        self.window_steps += 1

    def behind(self, names: list[str], period: float) -> str | None:
        """Realtime, called every few seconds: one line naming the robots that missed steps
        since the last call and where the period went (None: all kept up); resets the window."""
        steps, missed = self.window_steps, self.window_missed.copy()
        self.window_missed[:] = 0
        self.window_steps = 0
        if not steps or not missed.any():
            return None
        work = float(np.median(self.step_s[-steps:])) if self.step_s else 0.0
        who = ", ".join(f"{names[i]} {missed[i]}" for i in np.flatnonzero(missed))
        lat = [float(np.median(self.latency_by_robot[i][-50:])) * 1e3 for i in np.flatnonzero(missed)
               if self.latency_by_robot[i]]
        stage = (f"world_sim's own step takes {1e3 * work:.0f} ms of the {1e3 * period:.0f} ms period"
                 if work > 0.5 * period else
                 f"the robots' answers take {min(lat):.0f}-{max(lat):.0f} ms (median) of the {1e3 * period:.0f} ms period"
                 if lat else "the robots' answers did not come")
        return (f"realtime behind: of {steps} steps, missed answers — {who}; {stage}: "
                "those robots drove on stale commands")

    def stepping(self, worlds: Worlds, b: int, roles: list[int]) -> None:
        """World b is about to step: roles[i] is the role robot i runs (or NO_ROLE); the
        robots alive now spend this iteration in it."""
        alive = worlds.alive(b)
        for i, role in enumerate(roles):
            if role < len(ROLES) and alive[i]:
                self.role_time[i, role] += 1

    def stepped(self, worlds: Worlds, b: int, missed: int) -> None:
        """World b took a step: `missed` live robots had no fresh answer; the new world
        state (world.run_trace.world_rows: what the engine's twin of the run digests too) goes
        into the digest."""
        self.missed += missed
        self.digest.add_world(worlds, b)

    def role_shares(self) -> np.ndarray:
        return self.role_time / np.maximum(1, self.role_time.sum(axis=1, keepdims=True))

    def summary(self, worlds: Worlds, b: int, names: list[str], mode: str, seed: int, wall_s: float,
                lockstep_timeouts: int, events: dict[str, dict[str, int]]) -> dict:
        c = worlds.counters(b)
        shares = self.role_shares()
        lat = self.latencies
        realtime = mode == "realtime"
        return {"map": worlds.spec.name, "robots": worlds.N, "mode": mode, "seed": seed,
                "iterations": c["iterations"], "cleared": c["cleared"], "end": worlds.end_reason(b),
                "mines_delivered": c["mines_delivered"], "mines_total": int(worlds.n_mines),
                "intercepts": c["intercepts"], "repairs": c["repairs"], "deaths": c["deaths"],
                "wall_s": round(wall_s, 2), "iterations_per_s": round(c["iterations"] / max(1e-9, wall_s), 2),
                "latency_ms_p50": round(1e3 * float(np.percentile(lat, 50)), 2) if lat else None,
                "latency_ms_p99": round(1e3 * float(np.percentile(lat, 99)), 2) if lat else None,
                "missed_deadlines": self.missed if realtime else None,
                "late_answers": self.late if realtime else None,
                "missed_by_robot": {name: int(self.missed_by_robot[i]) for i, name in enumerate(names)}
                if realtime else None,
                "answer_ms_p50_by_robot": {name: round(1e3 * float(np.median(self.latency_by_robot[i])), 2)
                                           if self.latency_by_robot[i] else None for i, name in enumerate(names)}
                if realtime else None,
                "world_step_ms_p50": round(1e3 * float(np.median(self.step_s)), 2) if self.step_s else None,
                "world_step_ms_p99": round(1e3 * float(np.percentile(self.step_s, 99)), 2) if self.step_s else None,
                "lockstep_timeouts": None if realtime else lockstep_timeouts,
                "state_digest": self.digest.hexdigest(),
                "role_shares": {name: {ROLES[j]: round(float(shares[i, j]), 4) for j in range(len(ROLES))}
                                for i, name in enumerate(names)},
                "events": events}


def write_curve(out, rows: list[dict]) -> None:
    """A training's learning curve (one row per trial: world_sim with trials >= 1) as
    curve.json, curve.csv and curve.png in folder `out` (each written atomically)."""
    import csv
    import io
    import json
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from roleswitch_robot.files import atomic_path
    out = Path(out)
    with atomic_path(out / "curve.json") as tmp:
        tmp.write_text(json.dumps(rows, indent=1) + "\n")
    buf = io.StringIO()
    w = csv.writer(buf)
    n = len(rows[0]["role_shares"]) if rows else 0
    w.writerow(["trial", "episode", "iterations", "result", "cleared", "deaths", "end",
                *(f"robot{i + 1}_{r}" for i in range(n) for r in ROLES)])
    for r in rows:
        w.writerow([r["trial"], r["episode"], r["iterations"], r["result"], int(r["cleared"]), r["deaths"], r["end"],
                    *(v for robot in r["role_shares"] for v in robot)])
    with atomic_path(out / "curve.csv") as tmp:
        tmp.write_text(buf.getvalue())
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r["trial"] + 1 for r in rows], [r["result"] for r in rows], "o-")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("iterations (the paper's metric)")
    ax.set_title("learning on the node graph")
    fig.tight_layout()
    with atomic_path(out / "curve.png", suffix=".png") as tmp:
        fig.savefig(tmp)
    plt.close(fig)
